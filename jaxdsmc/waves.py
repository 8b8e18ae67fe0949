"""Hydrodynamic waves imposed on the box at t = 0 and their decay (``Box(waves=...)``, ``ModeTrace``,
``decay``; docs/box.md, "Imposed waves").

By Onsager's regression hypothesis a small macroscopic perturbation relaxes as the spontaneous fluctuations of
the same mode do, so an imposed wave measures the hydrodynamic rates that ``jaxdsmc.modes`` reads from the
fluctuations' time correlations, with a signal that does not shrink with N: a wave of amplitude A in a box of
N particles stands A sqrt(N) above the thermal noise of its mode, and one decay gives the rate to a few per cent.

A wave of wave number k = 2 pi m / L_a along axis a (``Wave``), on the uniform Maxwellian at T_0:

- "transverse": u_b(r) = A sqrt(T_0) sin(k r_a), b = (a + 1) mod d, a shear wave. Its nonlinear term
  (u . grad) u vanishes, so it is an exact solution of the Navier-Stokes equations at any amplitude; it decays
  as exp(-nu k^2 t) with nu = eta / (m n) (the only amplitude effect is the viscous heating, A^2 T_0 / (2 d) at
  most, which ``decay`` removes by measuring time in units of the changing mean free time);
- "longitudinal": u_a(r) = A sqrt(T_0) sin(k r_a): the two sound modes, exp(-Gamma k^2 t) cos(c_s k t) at
  linear order (no heat mode: it holds no velocity);
- "heat": n(r) = n_0 (1 - A cos(k r_a)) and T(r) = T_0 / (1 - A cos(k r_a)), a uniform pressure: the heat mode
  alone at linear order (the sound modes need a pressure or a velocity), decaying as exp(-D_T k^2 t),
  D_T = kappa / (n c_p). Its amplitude is read from q = e - h n, h = (d + 2) T / 2 (which holds no sound mode).

The textbook rates are those of the linearised hydrodynamics (docs/box.md, "Modes"); in the steady
representation of the cooling gas the anti-drag adds omega0 to a velocity mode's rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import jax
import jax.numpy as jnp
import numpy as np

from jaxdsmc import _validate, modes
from jaxdsmc._validate import BadInput
from jaxdsmc.state import ObservationWindow, pytree

F64 = jnp.float64
KINDS = ("transverse", "longitudinal", "heat")
#: The largest heat-wave amplitude along an axis (the summed A of its heat waves): the density
#: 1 - sum A cos stays above a half, and the positions' inverse CDF converges as sum A^n.
MAX_HEAT = 0.5


@dataclass(frozen=True)
class Wave:
    """A wave imposed at t = 0 (module docstring): ``kind`` one of ``KINDS``, ``amplitude`` A (in units of
    sqrt(T_0) for the velocity waves, in (0, 10]; relative, in (0, ``MAX_HEAT``], for the heat wave), wave vector
    along ``axis`` with ``harmonic`` m (k = 2 pi m / L_axis, m in [1, 10**6])."""

    kind: str = "transverse"
    amplitude: float = 0.1
    axis: int = 0
    harmonic: int = 1

    def check(self, dim: int) -> Wave:
        """This wave checked for a box in ``dim`` dimensions (``BadInput`` naming the field and its range)."""
        if self.kind not in KINDS:
            raise BadInput(f"Wave.kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        top = MAX_HEAT if self.kind == "heat" else 10.0
        amplitude = _validate.real("Wave.amplitude", self.amplitude, 0.0, top, lo_open=True)
        axis = _validate.integer("Wave.axis", self.axis, 0, dim - 1)
        harmonic = _validate.integer("Wave.harmonic", self.harmonic, 1, 10**6)
        return Wave(self.kind, amplitude, axis, harmonic)


def check_all(waves, dim: int) -> tuple:
    """The box's waves checked (a tuple of ``Wave``), the heat waves' summed amplitude per axis at most
    ``MAX_HEAT``."""
    if not isinstance(waves, (tuple, list)) or not all(isinstance(w, Wave) for w in waves):
        raise BadInput(f"box waves must be a tuple of jaxdsmc.Wave, got {waves!r}")
    waves = tuple(w.check(dim) for w in waves)
    for a in range(dim):
        total = sum(w.amplitude for w in waves if w.kind == "heat" and w.axis == a)
        if total > MAX_HEAT:
            raise BadInput(f"box waves: the heat waves along axis {a} sum to amplitude {total:g}, at most {MAX_HEAT}")
    return waves


def impose(scene, positions: jax.Array, velocities: jax.Array, temperature) -> tuple[jax.Array, jax.Array]:
    """The box's waves applied to uniform ``positions`` and Maxwellian ``velocities`` at ``temperature``."""
    box, d = scene.box, scene.dim
    r, v = positions.astype(F64), velocities.astype(F64)
    v0 = jnp.sqrt(jnp.asarray(temperature, F64))
    scale = jnp.ones(r.shape[:1], F64)
    for a in range(d):
        heat = [w for w in box.waves if w.kind == "heat" and w.axis == a]
        if not heat:
            continue
        ks = [2 * math.pi * w.harmonic / box.sides[a] for w in heat]

        # inverse CDF of the density 1 - sum A cos(k x): x = L U + sum A sin(k x) / k, a contraction (sum A < 1)
        def cdf_step(_, x, base=r[:, a], ks=ks, heat=heat):
            return base + sum(w.amplitude * jnp.sin(k * x) / k for w, k in zip(heat, ks, strict=True))

        x = jax.lax.fori_loop(0, 80, cdf_step, r[:, a])
        r = r.at[:, a].set(x)
        scale = scale / (1 - sum(w.amplitude * jnp.cos(k * x) for w, k in zip(heat, ks, strict=True)))
    v = v * jnp.sqrt(scale)[:, None]
    for w in box.waves:
        if w.kind != "heat":
            b = w.axis if w.kind == "longitudinal" else (w.axis + 1) % d
            phase = (2 * math.pi * w.harmonic / box.sides[w.axis]) * r[:, w.axis]
            v = v.at[:, b].add(w.amplitude * v0 * jnp.sin(phase))
    sides = jnp.asarray(box.sides, F64)
    r = jnp.where(r >= sides, r - sides, jnp.where(r < 0, r + sides, r))
    return r.astype(positions.dtype), v.astype(velocities.dtype)


@pytree
class ModeTraceCarry:
    """The carry of ``ModeTrace``: the amplitudes (samples, harmonics, d, d + 2) (real and imaginary parts) and
    the energy sum |v|^2 at the sample times, the times (NaN until reached) and the samples taken."""

    re: jax.Array
    im: jax.Array
    energy: jax.Array
    times: jax.Array
    count: jax.Array


@dataclass(frozen=True)
class ModeTrace:
    """The Fourier amplitudes A_m(k, t) of ``jaxdsmc.modes.amplitudes`` at k = 2 pi h / L_a for each ``harmonics``
    h and axis a, at t = 0 and after every sweep, for the first ``samples`` samples (a box scene only): the
    record of an imposed wave's decay (``decay``)."""

    samples: int = 200
    harmonics: tuple = (1,)

    def __post_init__(self):
        _validate.integer("ModeTrace.samples", self.samples, 2, 10**6)
        if not isinstance(self.harmonics, tuple) or not self.harmonics:
            raise BadInput(f"ModeTrace.harmonics must be a non-empty tuple of integers, got {self.harmonics!r}")
        for h in self.harmonics:
            _validate.integer("ModeTrace.harmonics", h, 1, 10**6)

    def _record(self, scene, carry: ModeTraceCarry, state) -> ModeTraceCarry:
        parts = [modes.amplitudes(scene, state.positions, state.velocities, h) for h in self.harmonics]
        re, im = jnp.stack([p[0] for p in parts]), jnp.stack([p[1] for p in parts])
        slot = jnp.minimum(carry.count, self.samples - 1).astype(jnp.int32)
        keep = carry.count < self.samples
        return replace(
            carry,
            re=jnp.where(keep, carry.re.at[slot].set(re), carry.re),
            im=jnp.where(keep, carry.im.at[slot].set(im), carry.im),
            energy=jnp.where(keep, carry.energy.at[slot].set(state.energy.astype(F64)), carry.energy),
            times=jnp.where(keep, carry.times.at[slot].set(state.time), carry.times),
            count=carry.count + 1,
        )

    def init(self, scene, state, settings: ObservationWindow) -> ModeTraceCarry:
        if scene.box is None:
            raise BadInput("ModeTrace: the trace is of a box scene (Scene(box=...))")
        d, s = scene.dim, self.samples
        zeros = jnp.zeros((s, len(self.harmonics), d, d + 2), F64)
        carry = ModeTraceCarry(
            re=zeros,
            im=zeros,
            energy=jnp.zeros((s,), F64),
            times=jnp.full((s,), jnp.nan, F64),
            count=jnp.zeros((), jnp.int32),
        )
        return self._record(scene, carry, state)

    def on_step(self, scene, carry, before, after, info, params, pairs):
        return carry

    def on_fold(self, scene, carry, state, params):
        return carry

    def on_sweep(self, scene, carry: ModeTraceCarry, state, params) -> ModeTraceCarry:
        return self._record(scene, carry, state)


@dataclass(frozen=True)
class WaveDecay:
    """The decay of an imposed wave over the walkers: ``rate`` gamma of its amplitude a(t) ~ exp(-gamma t) (for a
    "longitudinal" wave the damping of exp(-gamma t) cos(omega t), with ``omega``), jackknife errors over the
    walkers, the wave number ``k``, the fitted window [``t_min``, ``t_max``], the mean thermal temperature
    ``temperature`` over it (the rate is at that temperature), ``times``, ``amplitude`` (walkers' mean a(t) /
    a(0)) and ``temperatures`` (walkers' mean thermal T(t)) for plotting, and ``leave`` (W,), the rate fitted with
    each walker left out in turn (the jackknife's samples: fits across waves and runs whose walkers pair up,
    ``fit_quadratic``)."""

    kind: str
    k: float
    rate: tuple
    omega: tuple | None
    t_min: float
    t_max: float
    temperature: float
    walkers: int
    times: np.ndarray
    amplitude: np.ndarray
    temperatures: np.ndarray
    leave: np.ndarray


def _trace(run) -> tuple[ModeTrace, ModeTraceCarry]:
    from jaxdsmc import analysis

    return analysis._declared(run, ModeTrace), analysis.observable(run, ModeTrace)  # noqa: SLF001


def _profile(scene, wave: Wave, obs: ModeTrace, carry, temperature: np.ndarray) -> np.ndarray:
    """a(t) per walker (W, samples) of ``wave`` from the trace: 2/N times the sine projection of the moving
    momentum component, or the cosine projection of q = e - h n over h (``temperature`` (W, samples))."""
    if wave.harmonic not in obs.harmonics:
        raise BadInput(
            f"wave: harmonic {wave.harmonic} is not traced (ModeTrace.harmonics = {obs.harmonics}); trace "
            "every harmonic of the box's waves"
        )
    h = obs.harmonics.index(wave.harmonic)
    d, n = scene.dim, scene.particles
    re, im = carry.re[:, :, h, wave.axis], carry.im[:, :, h, wave.axis]  # (W, samples, d + 2)
    if wave.kind == "heat":
        enthalpy = (d + 2) * temperature / 2
        return 2 * (re[..., d + 1] - enthalpy * re[..., 0]) / (n * enthalpy)
    b = wave.axis if wave.kind == "longitudinal" else (wave.axis + 1) % d
    return -2 * im[..., 1 + b] / n  # A_b = sum u_b exp(-i k x): Im = -sum u_b sin(k x)


def _jackknife(fit, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """fit(mean of rows), its jackknife error over the rows and the leave-one-out fits."""
    w = rows.shape[0]
    total = rows.sum(axis=0)
    full = np.asarray(fit(total / w), float)
    leave = np.array([fit((total - rows[i]) / (w - 1)) for i in range(w)], float)
    return full, jackknife_error(leave), leave


def jackknife_error(leave: np.ndarray) -> np.ndarray:
    """The jackknife standard error from leave-one-out estimates ``leave`` (W, ...): sqrt((W - 1) var)."""
    w = leave.shape[0]
    return np.sqrt((w - 1) * np.mean((leave - leave.mean(axis=0)) ** 2, axis=0))


def decay(run, wave: Wave, t_min: float, floor: float = 0.25, t_max: float | None = None) -> WaveDecay:
    """The ``WaveDecay`` of ``wave`` (one of the box's waves) in a run with ``ModeTrace`` (tracing the harmonics
    of all the box's waves).

    The fit runs from ``t_min`` (past the kinetic transient, a few mean free times) to the last sample where the
    walkers' mean amplitude is at least ``floor`` of its start (a longitudinal wave: to the last sample), and no
    later than ``t_max`` if given (a growing wave, the unstable mode of the cooling gas, never falls below its
    floor: ``t_max`` ends the fit before its nonlinear regime; the rate is then negative). Without
    the steady representation's streaming the rate is fitted against the time in units of the mean free time at
    the window's mean temperature T_w, theta = int sqrt(T(t) / T_w) dt (hard particles: nu, D_T and Gamma scale as
    sqrt(T), so a wave's viscous heating, and free cooling, drop out), T(t) the thermal temperature (each velocity
    wave's flow energy a^2 / 2 per particle removed); with the streaming (T steady) against t. A weighted
    least-squares line of ln a (weights a^2: the noise of a is additive), or a damped cosine for a longitudinal
    wave. The rate is NaN (not measured) where the walkers' mean amplitude, or a jackknife sample's, is not positive
    in the window (the noise swamps the wave: too few particles or too small an amplitude)."""
    scene = run.scene
    if scene.box is None or wave not in scene.box.waves:
        raise BadInput(f"wave must be one of the run's box waves, got {wave!r}")
    obs, carry = _trace(run)
    flat = jax.tree.map(lambda x: np.asarray(x).reshape((-1,) + np.asarray(x).shape[2:]), carry)
    walkers = flat.times.shape[0]
    if walkers < 2:
        raise BadInput(f"run: the jackknife needs at least 2 walkers, got {walkers}")
    valid = np.all(np.isfinite(flat.times), axis=0)
    flat = replace(flat, re=flat.re[:, valid], im=flat.im[:, valid], energy=flat.energy[:, valid])
    times = flat.times[0][valid]
    d = scene.dim
    t_total = flat.energy / (scene.particles * d)
    profiles = {w: _profile(scene, w, obs, flat, t_total) for w in scene.box.waves if w.kind != "heat"}
    k = 2 * math.pi * wave.harmonic / scene.box.sides[wave.axis]

    def thermal_of(envelope):
        # the waves' energy per particle, a^2 / 4 each (a^2 / (2 d) in T), is not heat; a sound wave holds half
        # of its energy in the compression, so its whole energy follows the envelope of its oscillation
        flow = sum(envelope.get(w, p**2) for w, p in profiles.items())
        return t_total - flow / (2 * d)

    thermal = thermal_of({})
    a = _profile(scene, wave, obs, flat, thermal)
    mean = a.mean(axis=0)
    below = np.flatnonzero(np.abs(mean) < floor * abs(mean[0]))
    last = int(below[0]) - 1 if below.size and wave.kind != "longitudinal" else len(mean) - 1
    window = (times >= t_min) & (np.arange(len(times)) <= last)
    if t_max is not None:
        t_max = _validate.real("t_max", t_max, float(t_min), lo_open=True)
        window &= times <= t_max
    if np.count_nonzero(window) < 3:
        end = "" if t_max is None else f" (and t_max = {t_max:g})"
        raise BadInput(f"t_min: fewer than 3 samples between t_min = {t_min:g}{end} and the wave's decay to {floor:g}")
    for _ in range(2 if any(w.kind == "longitudinal" for w in profiles) else 1):
        t_w = float(thermal[:, window].mean())
        clock = times
        if not scene.streaming:
            step = np.sqrt(np.clip(thermal.mean(axis=0), 0, None) / t_w)
            clock = np.concatenate([[0.0], np.cumsum((step[1:] + step[:-1]) / 2 * np.diff(times))])
        rate, omega, leave = _fit(wave.kind, clock, window, a, k, t_w)
        if wave.kind == "longitudinal":
            damping = {wave: profiles[wave][:, :1] ** 2 * np.exp(-2 * rate[0] * clock)}
            thermal = thermal_of(damping)
    t_end = float(times[window][-1])
    return WaveDecay(
        wave.kind, k, rate, omega, float(t_min), t_end, t_w, walkers, times, mean / mean[0], thermal.mean(axis=0), leave
    )


def _fit(kind: str, clock: np.ndarray, window: np.ndarray, a: np.ndarray, k: float, t_w: float):
    """(rate, omega) with jackknife errors of the walkers' a(t) (rows) over ``window`` against ``clock``, and the
    leave-one-out rates."""
    x = clock[window]
    if kind == "longitudinal":

        def fit_osc(m):
            return modes._oscillation(x - x[0], m[window] / m[window][0], 3 * k * math.sqrt(2 * t_w), 2 * k)  # noqa: SLF001

        full, err, leave = _jackknife(fit_osc, a)
        return (float(full[1]), float(err[1])), (float(full[0]), float(err[0])), leave[:, 1]

    def fit_line(m):
        y = m[window]
        if np.any(y <= 0):
            return math.nan
        return -float(np.polyfit(x, np.log(y), 1, w=y)[0])

    full, err, leave = _jackknife(fit_line, a)
    return (float(full), float(err)), None, leave


def _coefficient_scale(decay_: WaveDecay, dim: int) -> tuple[str, float]:
    """The coefficient a transverse or heat wave's rate gives and the factor from the rate to it."""
    from jaxdsmc import theory

    unit = math.sqrt(2 * decay_.temperature) / (2 * theory.nu0(dim))
    if decay_.kind == "transverse":
        return "eta_star", 1 / (decay_.k**2 * unit)
    if decay_.kind == "heat":
        return "kappa_star", (dim - 1) / (dim * decay_.k**2 * unit)
    raise BadInput(f"decay: a transverse or a heat wave gives eta* or kappa*, got a {decay_.kind!r} wave")


def elastic_coefficient(decay_: WaveDecay, dim: int) -> dict[str, tuple]:
    """The elastic gas's coefficients from a decay (docs/box.md, "Modes"): eta* = nu / (l v0 / (2 nu0)) from a
    transverse wave, kappa* from a heat wave (D_T = kappa* (d / (d - 1)) l v0 / (2 nu0)), c_s = omega / k and
    Gamma = gamma / k^2 from a longitudinal one; v0 = sqrt(2 T) at the fit's temperature; (value, error) pairs."""
    rate, err = decay_.rate
    if decay_.kind != "longitudinal":
        name, scale = _coefficient_scale(decay_, dim)
        return {name: (rate * scale, err * scale)}
    k2 = decay_.k**2
    return {
        "sound_speed": (decay_.omega[0] / decay_.k, decay_.omega[1] / decay_.k),
        "sound_damping": (rate / k2, err / k2),
    }


def coefficient_leave(decay_: WaveDecay, dim: int) -> np.ndarray:
    """The leave-one-walker-out values (W,) of the eta* or kappa* of ``elastic_coefficient`` (a transverse or a
    heat wave), for ``fit_quadratic``."""
    return np.asarray(decay_.leave, float) * _coefficient_scale(decay_, dim)[1]


@dataclass(frozen=True)
class QuadraticFit:
    """y(x) = ``value`` (1 + ``coefficient`` x^2) = ``value`` + ``slope`` x^2 fitted to points (x_j, y_j):
    (estimate, standard error) pairs, the chi^2 of the points about the line with its degrees of freedom
    (``dof``), ``errors``, the points' standard errors the fit weighted them by, and, for a fit of leave-one-out
    values, ``leave`` (W, 3): c0, b and c1 fitted to each row (for a further fit of the fitted values)."""

    value: tuple
    coefficient: tuple
    slope: tuple
    chi2: float
    dof: int
    errors: tuple
    leave: np.ndarray | None = None


def fit_quadratic(x, values, errors=None, leave=None) -> QuadraticFit:
    """A weighted least-squares fit of y = c0 (1 + b x^2) (the line c0 + c1 x^2, b = c1 / c0): the extrapolation
    of a transport coefficient to k -> 0 (x = k lambda) or of its discretisation error (x = dx / lambda, dt /
    tau_c; docs/box.md, "Discretisation errors").

    Parameters
    ----------
    x, values : sequences of float
        The points (at least 2 distinct x, 3 for a chi^2).
    errors : sequence of float, optional
        Independent standard errors of the values: c0 and b get the least-squares covariance's errors.
    leave : array (W, points), optional
        Instead, the values with each of W walkers left out in turn, the walkers paired across the points
        (points of one run, or runs from one seed; runs of different seeds pair up as well): the fit is repeated
        on every row and c0 and b get jackknife errors, which hold whatever the points' correlation. The
        weights are then the points' jackknife errors.
    """
    x2 = np.asarray(x, float) ** 2
    y = np.asarray(values, float)
    if x2.ndim != 1 or y.shape != x2.shape or np.unique(x2).size < 2 or not np.all(np.isfinite(x2)):
        raise BadInput(f"fit_quadratic: x and values must be finite points at 2 or more distinct x, got {x!r}")
    if leave is not None:
        leave = np.asarray(leave, float)
        if leave.ndim != 2 or leave.shape[1] != y.size or leave.shape[0] < 2:
            raise BadInput(f"fit_quadratic: leave must be (walkers >= 2, {y.size}), got shape {leave.shape}")
        sigma = jackknife_error(leave)
    elif errors is not None:
        sigma = np.asarray(errors, float)
    else:
        raise BadInput("fit_quadratic: give the points' errors or their leave-one-out values")
    if sigma.shape != y.shape or not np.all(np.isfinite(sigma) & (sigma > 0)):
        raise BadInput(f"fit_quadratic: the points' errors must be finite and positive, got {sigma!r}")
    design = np.stack([np.ones_like(x2), x2], axis=1) / sigma[:, None]
    solve = np.linalg.pinv(design)  # (2, points): c = solve @ (y / sigma)

    def line(ys):
        return solve @ (ys / sigma)

    c0, c1 = line(y)
    chi2 = float(np.sum(((y - c0 - c1 * x2) / sigma) ** 2))
    fits = None
    if leave is not None:
        rows = np.array([line(r) for r in leave])
        fits = np.stack([rows[:, 0], rows[:, 1] / rows[:, 0], rows[:, 1]], axis=1)
        c0_err, b_err, c1_err = jackknife_error(fits)
    else:
        cov = solve @ solve.T
        grad = np.array([-c1 / c0**2, 1 / c0])  # of b = c1 / c0
        c0_err, b_err, c1_err = math.sqrt(cov[0, 0]), math.sqrt(float(grad @ cov @ grad)), math.sqrt(cov[1, 1])
    return QuadraticFit(
        (float(c0), float(c0_err)),
        (float(c1 / c0), float(b_err)),
        (float(c1), float(c1_err)),
        chi2,
        y.size - 2,
        tuple(float(s) for s in sigma),
        fits,
    )


# --- the three-mode fit of a longitudinal or heat wave (docs/box.md, "Elastic hydrodynamics";
# docs/box_cooling.md, "Longitudinal modes") ---------------------------------------------------------------------

#: The coefficients of ``instability.longitudinal_matrix`` that ``fit_longitudinal`` may leave free.
FIT_NAMES = ("sound_speed", "eta_star", "kappa_star", "mu_star")
#: The longitudinal fields ``LongitudinalTrace`` holds: rho = dn / n (cosine part), y = u_a / sqrt(T_w) (sine part),
#: theta = dT / T (cosine part), the real form of ``instability.LONGITUDINAL_FIELDS``.
TRACE_FIELDS = ("rho", "y", "theta")


@dataclass(frozen=True)
class LongitudinalCoefficients:
    """The coefficients of ``instability.longitudinal_matrix`` at the trace's temperature: the sound speed c_s
    (sqrt(gamma T) in Navier-Stokes, gamma = (d + 2) / d), eta*, kappa* and mu* (reduced units of
    ``jaxdsmc.theory``; mu* = 0 in the elastic gas)."""

    sound_speed: float
    eta_star: float
    kappa_star: float
    mu_star: float = 0.0

    def values(self) -> tuple:
        return tuple(getattr(self, name) for name in FIT_NAMES)


@dataclass(frozen=True)
class LongitudinalTrace:
    """The longitudinal fields of one wave vector (axis a, harmonic h: k = 2 pi h / L_a) per walker, from a
    ``ModeTrace``: ``fields`` (W, samples, 3) = (rho, y, theta) of ``TRACE_FIELDS`` at the sample ``times`` and
    on the ``clock`` the linearised equations run on (``longitudinal_trace``); ``window`` (samples,) the fitted
    samples, ``temperature`` T_w, the mean background temperature over the window, ``temperatures`` (samples,)
    the walkers' mean background temperature T(t), ``start`` (3,) the fields the box's waves imposed at t = 0
    (linear order), ``omega0`` the anti-drag of the steady representation (0 without it), ``dim``."""

    k: float
    times: np.ndarray
    clock: np.ndarray
    fields: np.ndarray
    window: np.ndarray
    temperature: float
    temperatures: np.ndarray
    start: np.ndarray
    omega0: float
    dim: int


def longitudinal_trace(run, axis: int = 0, harmonic: int = 1, t_min: float = 1.0, t_max: float | None = None,
                       omega0: float = 0.0) -> LongitudinalTrace:  # fmt: skip
    """The ``LongitudinalTrace`` of a run with ``ModeTrace`` at k = 2 pi ``harmonic`` / L_axis, fitted over
    [``t_min``, ``t_max``] (to the last sample if None); ``omega0`` the run's anti-drag (``Params.omega0``) where it
    streams in the steady representation.

    From the Fourier sums A_m = sum_i f_m(i) exp(-i k r_ia) of ``modes.amplitudes`` (a field f(x) = Re[f_k exp(i k
    x)] has A = N f_k / 2 at linear order): rho = 2 Re A_1 / N, y = -2 Im A_(1 + a) / (N sqrt(T_w)) (the flow
    u_a = y sqrt(T_w) sin k x), and the pressure P = rho + theta = 4 Re A_E / (d N T(t)) (the energy
    |v|^2 / 2 = (d / 2) n T at linear order). The background temperature T(t) is the thermal energy less the
    wave's own, T(t) = (2 / d) [E / N - T_w (y^2 + P^2 / gamma) / 4] (the acoustic energy, kinetic plus
    compression; a heat wave's is zero at linear order), from the walkers' mean fields. Without the steady
    representation's streaming the clock is theta = int sqrt(T(t) / T_w) dt, as in ``decay`` (hard particles: every
    rate of the linearised equations scales as sqrt(T), so the heating by the wave's dissipation drops out); with it
    (T steady), the time.

    Parameters
    ----------
    run : Run
        A box run with ``ModeTrace`` tracing ``harmonic``, at least 2 walkers.
    axis, harmonic : int
        The wave vector k = 2 pi ``harmonic`` / L_axis (the box's longitudinal or heat waves along it give the
        known start).
    t_min, t_max : float
        The fitted window (at least 8 samples), in the run's time.
    omega0 : float
        The anti-drag of the steady representation, >= 0 (0 for the elastic or freely cooling gas).
    """
    scene = run.scene
    if scene.box is None:
        raise BadInput("run: the longitudinal trace is of a box scene (Scene(box=...))")
    d, n = scene.dim, scene.particles
    axis = _validate.integer("axis", axis, 0, d - 1)
    omega0 = _validate.real("omega0", omega0, 0.0)
    obs, carry = _trace(run)
    if harmonic not in obs.harmonics:
        raise BadInput(f"harmonic: {harmonic!r} is not traced (ModeTrace.harmonics = {obs.harmonics})")
    h = obs.harmonics.index(harmonic)
    flat = jax.tree.map(lambda x: np.asarray(x).reshape((-1,) + np.asarray(x).shape[2:]), carry)
    if flat.times.shape[0] < 2:
        raise BadInput(f"run: the jackknife needs at least 2 walkers, got {flat.times.shape[0]}")
    valid = np.all(np.isfinite(flat.times), axis=0)
    times = flat.times[0][valid]
    re, im = flat.re[:, valid, h, axis], flat.im[:, valid, h, axis]  # (W, samples, d + 2)
    energy = flat.energy[:, valid] / (2 * n)  # E / N, the carry's sum being of |v|^2
    gamma = (d + 2) / d
    rho = 2 * re[..., 0] / n
    t_w = float(energy.mean()) * 2 / d
    window = times >= _validate.real("t_min", t_min, 0.0)
    if t_max is not None:
        window &= times <= _validate.real("t_max", t_max, float(t_min), lo_open=True)
    if np.count_nonzero(window) < 8:
        raise BadInput(f"t_min: fewer than 8 samples in the window [{t_min:g}, {t_max}] of the trace")
    for _ in range(3):  # T_w and T(t) fixed together (the wave's energy is a few per cent of the heat at most)
        y = -2 * im[..., 1 + axis] / (n * math.sqrt(t_w))
        pressure = 4 * re[..., d + 1] / (d * n * t_w)
        wave_energy = t_w * (y.mean(0) ** 2 + pressure.mean(0) ** 2 / gamma) / 4
        temperatures = 2 / d * (energy.mean(0) - wave_energy)
        t_w = float(temperatures[window].mean())
    pressure = 4 * re[..., d + 1] / (d * n * temperatures)
    clock = times
    if not scene.streaming:
        step = np.sqrt(np.clip(temperatures, 0, None) / t_w)
        clock = np.concatenate([[0.0], np.cumsum((step[1:] + step[:-1]) / 2 * np.diff(times))])
    start = np.zeros(3)
    t0 = float(temperatures[0])
    for w in scene.box.waves:
        if w.axis == axis and w.harmonic == harmonic:
            if w.kind == "heat":
                start += [-w.amplitude, 0.0, w.amplitude]
            elif w.kind == "longitudinal":
                start[1] += w.amplitude * math.sqrt(t0 / t_w)
    k = 2 * math.pi * harmonic / scene.box.sides[axis]
    fields = np.stack([rho, y, pressure - rho], axis=-1)
    return LongitudinalTrace(k, times, clock, fields, window, t_w, temperatures, start, omega0, d)


@dataclass(frozen=True)
class LongitudinalFit:
    """The three-mode fit of ``fit_longitudinal``: (value, jackknife error) pairs of the coefficients (error 0 for
    those held fixed; ``free`` names the fitted ones) and of what they give at the trace's k and T_w: the sound
    damping ``sound_damping`` Gamma = [2 (d - 1) / d nu + 2 / (d + 2) D_kappa + d / (d + 2) D_mu] / 2 (elastic:
    [2 (d - 1) / d nu + (gamma - 1) D_T] / 2), the heat diffusivity ``heat_diffusivity`` D_T = kappa* d / (d - 1) e,
    the eigenvalues of the fitted matrix (``heat``, the real one, and ``sound`` = (Re, |Im|) of the pair, None where
    all three are real), ``start`` the fields at t = 0 (fitted, or the trace's known start with zero errors);
    the fit's ``chi2`` over ``points`` values (the walkers' mean of the fields ``use``, each weighted by its noise
    pooled over the window, ``noise``, the standard error of the mean per field), ``chi2_null`` the mean of its
    null distribution and ``p_value`` the fraction of ``flips`` noise draws that exceed it (the walkers'
    deviations from their mean with random signs, which keep the noise's correlation in time, put on the fitted
    signal and refitted to linear order), ``walkers``, the window [``t_min``, ``t_max``] on the
    clock, ``leave`` (W, len(free)) the leave-one-walker-out fits, and ``clock``, ``mean`` and ``model``
    (samples, 3) for plotting."""

    free: tuple
    use: tuple
    noise: tuple
    sound_speed: tuple
    eta_star: tuple
    kappa_star: tuple
    mu_star: tuple
    sound_damping: tuple
    heat_diffusivity: tuple
    heat: tuple | None
    sound: tuple | None
    start: tuple
    chi2: float
    points: int
    chi2_null: float
    p_value: float
    flips: int
    walkers: int
    k: float
    temperature: float
    t_min: float
    t_max: float
    leave: np.ndarray
    clock: np.ndarray
    mean: np.ndarray
    model: np.ndarray


def _scale(temperature: float, dim: int) -> float:
    """e = l v0 / (2 nu0-hat) at ``temperature`` (v0 = sqrt(2 T)): nu = eta* e (docs/box_cooling.md)."""
    from jaxdsmc import theory

    return math.sqrt(2 * temperature) / (2 * theory.nu0(dim))


def sound_damping(coefficients: LongitudinalCoefficients, temperature: float, dim: int) -> float:
    """The Navier-Stokes sound damping Gamma (the sound pair decays as exp(-Gamma k^2 t) at small k) of the
    coefficients at ``temperature``: Gamma = [2 (d - 1) / d nu + 2 / (d + 2) D_kappa + d / (d + 2) D_mu] / 2
    (docs/box_cooling.md, "Its modes"), which for the elastic gas (mu* = 0, D_kappa = gamma D_T) is the textbook
    Gamma = [2 (d - 1) / d nu + (gamma - 1) D_T] / 2 (L. D. Landau and E. M. Lifshitz, Fluid Mechanics, 2nd ed.,
    section 79, with 4 / 3 -> 2 (d - 1) / d and no bulk viscosity; J.-P. Hansen and I. R. McDonald, Theory of
    Simple Liquids, chapter 8)."""
    d = _validate.choice("dim", dim, (2, 3))
    e = _scale(temperature, d)
    nu = coefficients.eta_star * e
    d_kappa = coefficients.kappa_star * (d + 2) / (d - 1) * e
    d_mu = coefficients.mu_star * (d + 2) / (d - 1) * e
    return (2 * (d - 1) / d * nu + 2 / (d + 2) * d_kappa + d / (d + 2) * d_mu) / 2


def longitudinal_solution(clock, k: float, omega0: float, temperature: float, coefficients: LongitudinalCoefficients,
                          start, dim: int = 2) -> np.ndarray:  # fmt: skip
    """The fields (samples, 3) of ``TRACE_FIELDS`` under the linearised Navier-Stokes equations
    (``instability.longitudinal_matrix`` in real form: y = i w_k sqrt(gamma T) / c_s) from ``start`` at clock 0:
    x(t) = exp(M t) x(0), the sum of the three modes that the start excites."""
    from jaxdsmc import instability

    d = _validate.choice("dim", dim, (2, 3))
    c = coefficients
    m = instability.longitudinal_matrix(k, omega0, temperature, c.eta_star, c.kappa_star, c.mu_star, d,
                                        sound_speed=c.sound_speed)  # fmt: skip
    # w_k = -i y / s with s = c / sqrt(T) (the data's velocity is in units sqrt(T_w)): x_complex = D x_real
    s = c.sound_speed / math.sqrt((d + 2) / d * temperature)
    dmat = np.diag([1.0, -1j / s, 1.0])
    real = np.linalg.solve(dmat, m @ dmat)
    lam, vec = np.linalg.eig(real.real)
    t = np.asarray(clock, float)
    if np.linalg.cond(vec) < 1e8:
        coef = np.linalg.solve(vec, np.asarray(start, float))
        return ((vec * coef) @ np.exp(np.outer(lam, t))).real.T
    from scipy.linalg import expm  # a (near) defective matrix: the exponential itself

    return np.einsum("tij,j->ti", expm(real.real[None] * t[:, None, None]), np.asarray(start, float))


def fit_longitudinal(trace: LongitudinalTrace, guess: LongitudinalCoefficients,
                     free: tuple = ("sound_speed", "eta_star", "kappa_star"), fit_start: bool = True,
                     use: tuple = TRACE_FIELDS, flips: int = 2000, seed: int = 0) -> LongitudinalFit:  # fmt: skip
    """Fit the exact solution of the linearised Navier-Stokes equations to a longitudinal or heat wave's three
    fields (``LongitudinalTrace``): the ``LongitudinalFit``.

    The model is x(t) = exp(M t) x(0) with M = ``instability.longitudinal_matrix`` at the trace's k, omega0 and
    T_w (docs/box_cooling.md, "The equations"; for omega0 = 0 and mu* = 0 the textbook elastic system, docs/box.md
    "Modes"), so the heat mode that a velocity wave excites (and the sound that a heat wave excites) is part of it,
    where a damped cosine or a single exponential (``decay``) leaves it out. All three fields of the walkers' mean
    are fitted at once by least squares over the window, each weighted by its noise (the walkers' variance pooled
    over the window); the jackknife over the walkers gives the errors, whatever the noise's correlation in time.

    Parameters
    ----------
    trace : LongitudinalTrace
        From ``longitudinal_trace``.
    guess : LongitudinalCoefficients
        The start of the fit, and the values of the coefficients not in ``free``.
    free : tuple of str
        The coefficients fitted, a non-empty subset of ``FIT_NAMES``.
    fit_start : bool
        Fit x(0) as well (3 more parameters; the kinetic transient of the first mean free times shifts the modes'
        amplitudes from those of the imposed start), or hold it at the trace's known ``start``.
    use : tuple of str
        The fields fitted, a non-empty subset of ``TRACE_FIELDS`` (all three by default; ("rho", "y"), the
        conserved density and momentum alone, leave out theta, whose normalisation by the changing background
        temperature is exact only at linear order).
    flips : int
        Noise draws of the chi2's null distribution (``LongitudinalFit``), in [10, 10**6].
    seed : int
        Of the draws' random signs.
    """
    from scipy.optimize import least_squares

    if not isinstance(trace, LongitudinalTrace):
        raise BadInput(f"trace must be a waves.LongitudinalTrace, got {type(trace).__name__}")
    if not isinstance(guess, LongitudinalCoefficients):
        raise BadInput(f"guess must be a waves.LongitudinalCoefficients, got {type(guess).__name__}")
    for name in FIT_NAMES[:3]:
        _validate.real(f"guess.{name}", getattr(guess, name), 0.0, lo_open=True)
    _validate.real("guess.mu_star", guess.mu_star)
    free = tuple(free) if isinstance(free, (tuple, list)) else (free,)
    if not free or len(set(free)) != len(free) or any(f not in FIT_NAMES for f in free):
        raise BadInput(f"free must be distinct names among {', '.join(FIT_NAMES)}, got {free!r}")
    flips = _validate.integer("flips", flips, 10, 10**6)
    use = tuple(use) if isinstance(use, (tuple, list)) else (use,)
    if not use or len(set(use)) != len(use) or any(f not in TRACE_FIELDS for f in use):
        raise BadInput(f"use must be distinct names among {', '.join(TRACE_FIELDS)}, got {use!r}")
    cols = [TRACE_FIELDS.index(f) for f in use]
    fields, window = np.asarray(trace.fields, float), np.asarray(trace.window, bool)
    walkers = fields.shape[0]
    if fields.ndim != 3 or fields.shape[2] != 3 or walkers < 3 or window.shape != fields.shape[1:2]:
        raise BadInput(f"trace.fields must be (walkers >= 3, samples, 3) with a window per sample, got {fields.shape}")
    if not np.all(np.isfinite(fields[:, window])):
        raise BadInput("trace.fields: not finite in the window")
    clock = np.asarray(trace.clock, float)
    data = fields[:, window][..., cols]  # (W, S, fields used)
    sigma = np.sqrt(data.var(axis=0, ddof=1).mean(axis=0) / walkers)  # per field: the noise of the mean
    if not np.all(sigma > 0):
        raise BadInput("trace.fields: a field without noise across the walkers (identical walkers?)")
    base = list(guess.values())
    index = [FIT_NAMES.index(f) for f in free]
    positive = [f != "mu_star" for f in free]
    k, omega0, t_w, d = trace.k, trace.omega0, trace.temperature, trace.dim

    times = clock[window]

    def coefficients_of(q):
        values = list(base)
        for i, j in enumerate(index):
            values[j] = float(q[i])
        return LongitudinalCoefficients(*values)

    def basis(q):
        # the solutions from the three unit starts (samples, fields used, 3): the model is linear in x(0), which
        # is therefore solved for at every q (variable projection), and only the coefficients are searched
        coef = coefficients_of(q)
        return np.stack([longitudinal_solution(times, k, omega0, t_w, coef, e, d)[:, cols] for e in np.eye(3)], -1)

    def start_of(b, mean):
        if not fit_start:
            return np.asarray(trace.start, float)
        return np.linalg.lstsq((b / sigma[:, None]).reshape(-1, 3), (mean / sigma).ravel(), rcond=None)[0]

    def residual(q, mean):
        b = basis(q)
        return ((mean - b @ start_of(b, mean)) / sigma).ravel()

    q0 = np.array([base[j] for j in index], float)
    lower = np.array([1e-6 if pos else -np.inf for pos in positive])
    q0 = np.maximum(q0, lower + 1e-6)

    def fit(mean, starts):
        outs = [least_squares(residual, s, args=(mean,), bounds=(lower, np.inf), xtol=1e-10) for s in starts]
        best = min(outs, key=lambda o: o.cost)
        return np.concatenate([best.x, start_of(basis(best.x), mean)])

    # several starts (each positive coefficient 0.6 and 1.6 times the guess as well): the three-field misfit
    # has more than one minimum
    starts = [q0] + [
        q0 * np.where(np.arange(q0.size) == i, f, 1.0) for i in np.flatnonzero(positive) for f in (0.6, 1.6)
    ]
    total = data.sum(axis=0)
    best_p = fit(total / walkers, starts)
    leave = np.array([fit((total - data[i]) / (walkers - 1), [best_p[: len(index)]]) for i in range(walkers)])

    def unpack(p):
        return coefficients_of(p[: len(index)]), p[len(index) :]

    def derived(p):
        from jaxdsmc import instability

        coef, x0 = unpack(p)
        lam = np.linalg.eigvals(
            instability.longitudinal_matrix(
                k, omega0, t_w, coef.eta_star, coef.kappa_star, coef.mu_star, d, sound_speed=coef.sound_speed
            )  # fmt: skip
        )
        pair = lam[np.abs(lam.imag) > 1e-9 * max(1.0, float(np.abs(lam).max()))]
        heat = float(lam[np.argmin(np.abs(lam.imag))].real) if pair.size == 2 else math.nan
        sound = (float(pair[0].real), float(abs(pair[0].imag))) if pair.size == 2 else (math.nan, math.nan)
        e = _scale(t_w, d)
        return np.array(
            [*coef.values(), sound_damping(coef, t_w, d), coef.kappa_star * d / (d - 1) * e, heat, *sound, *x0]
        )

    full, rows = derived(best_p), np.array([derived(p) for p in leave])
    err = jackknife_error(rows)
    pairs = [(float(v), float(e)) for v, e in zip(full, err, strict=True)]
    fixed_start = not fit_start
    if fixed_start:
        pairs[-3:] = [(float(v), 0.0) for v in trace.start]
    # the chi2's null: the walkers' deviations with random signs (the noise of the mean, its time correlation kept)
    # on the fitted signal, refitted to linear order (the residual of its projection off the fit's Jacobian)
    q_best, x_best = best_p[: len(index)], best_p[len(index) :]
    chi2 = float(np.sum(residual(q_best, total / walkers) ** 2))
    dev = ((data - total / walkers) / sigma).reshape(walkers, -1) * math.sqrt(1 / (walkers * (walkers - 1)))
    signs = np.random.default_rng(seed).choice([-1.0, 1.0], size=(flips, walkers))
    noise = signs @ dev  # (flips, points)
    # the Jacobian of the weighted model in all the fitted parameters (the coefficients by central differences,
    # the start exactly: the basis)
    columns = []
    for i in range(len(index)):
        h = 1e-6 * max(1.0, abs(q_best[i]))
        up, down = q_best.copy(), q_best.copy()
        up[i] += h
        down[i] -= h
        columns.append(((basis(up) - basis(down)) @ x_best / (2 * h) / sigma).ravel())
    if fit_start:
        columns += list((basis(q_best) / sigma[:, None]).reshape(-1, 3).T)
    q, _ = np.linalg.qr(np.stack(columns, axis=1))
    null = np.sum(noise**2, axis=1) - np.sum((noise @ q) ** 2, axis=1)
    heat = pairs[6] if math.isfinite(full[6]) else None
    sound = (pairs[7], pairs[8]) if math.isfinite(full[7]) else None
    return LongitudinalFit(
        free=free,
        use=use,
        noise=tuple(float(x) for x in sigma),
        sound_speed=pairs[0] if "sound_speed" in free else (pairs[0][0], 0.0),
        eta_star=pairs[1] if "eta_star" in free else (pairs[1][0], 0.0),
        kappa_star=pairs[2] if "kappa_star" in free else (pairs[2][0], 0.0),
        mu_star=pairs[3] if "mu_star" in free else (pairs[3][0], 0.0),
        sound_damping=pairs[4],
        heat_diffusivity=pairs[5],
        heat=heat,
        sound=sound,
        start=tuple(pairs[-3:]),
        chi2=chi2,
        points=int(data[0].size),
        chi2_null=float(null.mean()),
        p_value=float(np.mean(null >= chi2)),
        flips=flips,
        walkers=walkers,
        k=float(k),
        temperature=float(t_w),
        t_min=float(times[0]),
        t_max=float(times[-1]),
        leave=leave[:, : len(index)],
        clock=clock,
        mean=fields.mean(axis=0),
        model=longitudinal_solution(clock, k, omega0, t_w, coefficients_of(q_best), x_best, d),
    )
