"""Host-side analysis of box runs (``Scene(box=...)``, ``jaxdsmc box``), in NumPy: the hydrodynamic fields on
the cell grid (density, flow velocity, temperature, vorticity), the particles per cell, the modes' normalised
autocorrelations with their errors over the replicas, the decay rates and the transport coefficients they imply,
and the discretisation against the mean free path and time.

The modes follow ``jaxdsmc.modes``: along each axis a the smallest wave vector k = 2 pi / L_a, the fields
density, longitudinal momentum (along a), transverse momentum (along the next axis), energy, and the heat mode
q = e - (d + 2)/2 T rho, which in the linearised hydrodynamics of the elastic gas is the entropy mode, decoupled
from the sound modes (docs/commands.md, "box"): its autocorrelation decays as exp(-D_T k^2 t) with
D_T = kappa / (n c_p), c_p = (d + 2)/2, and the transverse one as exp(-nu k^2 t) with nu = eta / (m n). With
eta = eta* eta0, eta0 / (m n) = l v0 / (2 nu0) and kappa0 = d (d + 2) eta0 / (2 (d - 1) m) (nu0 in units v0 / l,
``jaxdsmc.theory.nu0``):

    eta* = 2 nu0 gamma_transverse / (k^2 v0),     kappa* = 2 nu0 (d - 1) gamma_heat / (d k^2 v0),

v0 = sqrt(2 T). In the cooling gas (alpha < 1) the modes are not those simple decays (the streaming's
anti-drag acts on the flow, the temperature couples to the density through the cooling), so only the fitted
rates are given there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from jaxdsmc import geometry, theory
from jaxdsmc.analysis import mean_sem
from jaxdsmc.modes import FIELDS, ModeCorrelations, decay_rate, mode_curves
from jaxdsmc.results import AxisModes, CellStatistics, Curve, DecayFit, Discretisation, ValueErr

#: The elastic Chapman-Enskog eta* and kappa* of hard disks (d = 2) and spheres (d = 3): Gass for disks, Chapman
#: and Cowling Ch. 10 for spheres (docs/physics.md, "First Sonine approximations"; docs/validation.md).
CHAPMAN_ENSKOG = {2: (1.021971, 1.029724), 3: (1.016034, 1.025218)}
#: The decay fits start at this many mean free times (the kinetic part of the correlations, which decays at
#: the collision frequency, is then below exp(-5) of its start).
FIT_START = 5.0
#: The floor of the fits: the last lag used is the last one where the mean C(t) / C(0) is at least this.
FIT_FLOOR = 0.3
#: A mode whose C(k, 0) / N exceeds this many times an ideal gas's marks a gas that has left the homogeneous
#: state (the vortices and clusters of the shearing instability, docs/box_cooling.md): a stable homogeneous
#: cooling state enhances its transverse mode by a few times (3.9 in a box of 0.82 L_perp at alpha = 0.8, measured in
#: tests/test_box_cooling.py).
INHOMOGENEOUS = 10.0
#: The fields of the modes' report, and the index (in ``ModeCorrelations.field``) of those with one.
CURVES = ("transverse", "longitudinal", "density", "heat")
#: Below this many particles per cell on average the collision partners are too few (a warning).
FEW_PER_CELL = float(geometry.MIN_PER_CELL)


def cell_labels(positions: np.ndarray, sides, cells) -> np.ndarray:
    """The linear cell label (axis 0 slowest) of ``positions`` (..., N, d) in [0, L_a), int64: the arithmetic of
    ``jaxdsmc.cells.cell_index`` (the product in the positions' dtype), so a particle is in the cell the
    engine grouped it in."""
    positions = np.asarray(positions)
    label = np.zeros(positions.shape[:-1], np.int64)
    for a, (side, n) in enumerate(zip(sides, cells, strict=True)):
        scale = np.asarray(n / side, positions.dtype)
        c = np.minimum((positions[..., a] * scale).astype(np.int64), n - 1)
        label = label * n + c
    return label


@dataclass(frozen=True)
class CellFields:
    """The hydrodynamic fields on the cell grid of every replica (float64; NaN where a cell is empty):
    ``density`` (R, *cells) the particles of the cell over the mean N / C; ``velocity`` (R, d, *cells) the mean
    velocity of its particles; ``temperature`` (R, *cells) sum |v - u|^2 / (d n_c) over its n_c particles (0 with
    one particle); ``vorticity`` (R, *cells) d u_y/dx - d u_x/dy for d = 2, (R, 3, *cells) the curl for d = 3, by
    central differences on the periodic grid (NaN next to an empty cell; 0 along an axis of one or two cells,
    where the two neighbours are the same cell)."""

    density: np.ndarray
    velocity: np.ndarray
    temperature: np.ndarray
    vorticity: np.ndarray


def cell_fields(positions: np.ndarray, velocities: np.ndarray, sides, cells) -> CellFields:
    """The ``CellFields`` of the states ``positions`` and ``velocities``, each (R, N, d), by ``np.bincount``."""
    positions, v = np.asarray(positions), np.asarray(velocities, np.float64)
    replicas, n, d = v.shape
    n_cells = math.prod(cells)
    flat = (cell_labels(positions, sides, cells) + n_cells * np.arange(replicas)[:, None]).ravel()
    size = replicas * n_cells
    counts = np.bincount(flat, minlength=size).astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.stack([np.bincount(flat, weights=v[..., a].ravel(), minlength=size) / counts for a in range(d)])
        peculiar = v.reshape(-1, d) - u[:, flat].T
        temperature = np.bincount(flat, weights=(peculiar**2).sum(-1), minlength=size) / (d * counts)
    grid = (replicas, *cells)
    velocity = np.moveaxis(u.reshape(d, *grid), 0, 1)
    return CellFields(
        density=counts.reshape(grid) / (n / n_cells),
        velocity=velocity,
        temperature=temperature.reshape(grid),
        vorticity=vorticity(velocity, [s / c for s, c in zip(sides, cells, strict=True)]),
    )


def _derivative(f: np.ndarray, axis: int, spacing: float) -> np.ndarray:
    """d f / d x_axis by central differences on the periodic grid; ``f`` (R, *cells)."""
    return (np.roll(f, -1, axis=1 + axis) - np.roll(f, 1, axis=1 + axis)) / (2 * spacing)


def vorticity(velocity: np.ndarray, cell_sides) -> np.ndarray:
    """The vorticity of the flow ``velocity`` (R, d, *cells) on the periodic grid of cell sides ``cell_sides``:
    (R, *cells) d u_y/dx - d u_x/dy for d = 2, (R, 3, *cells) the curl for d = 3."""
    d = velocity.shape[1]

    def grad(comp: int, axis: int) -> np.ndarray:
        return _derivative(velocity[:, comp], axis, cell_sides[axis])

    if d == 2:
        return grad(1, 0) - grad(0, 1)
    return np.stack([grad(2, 1) - grad(1, 2), grad(0, 2) - grad(2, 0), grad(1, 0) - grad(0, 1)], axis=1)


@dataclass
class FieldSeries:
    """The fields at chosen times (``jaxdsmc box --fields-every``): one (times per replica, ``CellFields``)
    per snapshot, and the box."""

    sides: tuple
    cells: tuple
    times: list
    snapshots: list

    def add(self, times: np.ndarray, positions: np.ndarray, velocities: np.ndarray) -> None:
        self.times.append(np.asarray(times, np.float64))
        self.snapshots.append(cell_fields(positions, velocities, self.sides, self.cells))

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays of the .npz file: ``times`` (S, R) and each field with the snapshots first, (S, R, ...);
        ``sides`` and ``cells`` of the box."""
        out = {"times": np.stack(self.times), "sides": np.asarray(self.sides), "cells": np.asarray(self.cells)}
        for name in ("density", "velocity", "temperature", "vorticity"):
            out[name] = np.stack([getattr(s, name) for s in self.snapshots])
        return out


def cell_statistics(positions: np.ndarray, sides, cells) -> CellStatistics:
    """Particles per cell of the states ``positions`` (R, N, d), pooled over the cells of every replica."""
    positions = np.asarray(positions)
    replicas, n = positions.shape[:2]
    n_cells = math.prod(cells)
    flat = (cell_labels(positions, sides, cells) + n_cells * np.arange(replicas)[:, None]).ravel()
    counts = np.bincount(flat, minlength=replicas * n_cells)
    return CellStatistics(
        cells=n_cells,
        mean=float(np.mean(counts)),
        variance=float(np.var(counts)),
        empty_fraction=float(np.mean(counts == 0)),
        uniform_variance=n / n_cells * (1 - 1 / n_cells),
        uniform_empty_fraction=float((1 - 1 / n_cells) ** n),
    )


def normalised(curves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """C(t) / C(0) of the mean of ``curves`` (R, lags) over the replicas, and its jackknife standard error over
    them (NaN with one replica)."""
    curves = np.asarray(curves, np.float64)
    replicas = curves.shape[0]
    total = curves.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        value = total / total[0]
        if replicas < 2:
            return value, np.full_like(value, np.nan)
        leave = total - curves
        leave = leave / leave[:, :1]
        err = np.sqrt((replicas - 1) * np.mean((leave - leave.mean(axis=0)) ** 2, axis=0))
    return value, err


def ideal_structure_factors(dim: int, temperature: float) -> dict[str, float]:
    """C_mm(k, 0) / N of ``FIELDS`` for uncorrelated uniform positions and Maxwellian velocities at T."""
    t = temperature
    return {
        "density": 1.0,
        "longitudinal": t,
        "transverse": t,
        "energy": dim * (dim + 2) * t * t / 4,
        "heat": (dim + 2) * t * t / 2,
    }


def _fit(curves: np.ndarray, lag_times: np.ndarray, t_min: float) -> DecayFit:
    """``decay_rate`` of ``curves`` (R, lags) from ``t_min``, as the result's ``DecayFit`` (NaN where the data
    cannot give it: one replica, no lag above the floor, no sample pairs)."""
    nan = DecayFit(rate=math.nan, rate_err=math.nan, t_min=math.nan, t_max=math.nan)
    good = np.all(np.isfinite(curves), axis=0)
    if curves.shape[0] < 2 or not good[0] or np.sum(curves[:, 0]) <= 0:
        return nan
    keep = np.flatnonzero(~good)
    last = int(keep[0]) if keep.size else curves.shape[1]
    with np.errstate(invalid="ignore", divide="ignore"):
        fit = decay_rate(curves[:, :last], lag_times[:last], t_min, floor=FIT_FLOOR)
    return DecayFit(rate=fit.rate, rate_err=fit.error, t_min=fit.t_min, t_max=fit.t_max)


def _coefficient(fit: DecayFit, factor: float) -> tuple[float, float]:
    """``factor`` times the fitted rate, with its error (the temperature's error is negligible beside it)."""
    return factor * fit.rate, abs(factor) * fit.rate_err


def axis_modes(
    corr: ModeCorrelations,
    sides,
    dim: int,
    particles: int,
    temperatures: np.ndarray,
    temperature: float,
    elastic: bool,
) -> tuple[list[AxisModes], list[str]]:
    """The modes along every axis of a box run: structure factors, normalised autocorrelations, the decay rates
    of the transverse and heat modes fitted from ``FIT_START`` mean free times on, and at ``elastic`` the eta*
    and kappa* they imply (module docstring), with a warning for each rate the data cannot give.
    ``temperatures`` (R,): each replica's mean temperature, for its heat mode; ``temperature``: the mean, for
    v0 and the ideal-gas values."""
    v0 = math.sqrt(2 * temperature) if temperature > 0 else math.nan
    t_min = FIT_START * geometry.mean_free_time(dim, temperature) if temperature > 0 else math.inf
    nu0 = theory.nu0(dim)
    lam = geometry.mean_free_path(dim)
    out, warnings = [], []
    for axis, side in enumerate(sides):
        k = 2 * math.pi / side
        curves = mode_curves(corr, axis, temperatures)
        statics = {}
        for name in FIELDS:
            mean, err = mean_sem(curves[name][:, 0] / particles)
            statics[name] = ValueErr(value=float(mean), err=float(err))
        normed = {}
        for name in CURVES:
            value, err = normalised(curves[name])
            normed[name] = Curve(value=value.tolist(), err=err.tolist())
        # (the lag FIT_START tau_c itself included: the sample spacing is about one tau_c)
        transverse = _fit(curves["transverse"], corr.lag_times, t_min * (1 - 1e-9))
        heat = _fit(curves["heat"], corr.lag_times, t_min * (1 - 1e-9))
        ideal = ideal_structure_factors(dim, temperature)
        for name in ("transverse", "density"):
            ratio = statics[name].value / ideal[name]
            if ratio > INHOMOGENEOUS:
                warnings.append(
                    f"the gas left the homogeneous state: along axis {axis} the {name} mode's C(k, 0) / N is "
                    f"{ratio:.3g} times an ideal gas's (at most {INHOMOGENEOUS:g} expected of a homogeneous gas): the "
                    "averages (T, a2, zeta0) are of the inhomogeneous gas, not of the homogeneous cooling state"
                )
        for name, fit in (("transverse", transverse), ("heat", heat)):
            if not math.isfinite(fit.rate):
                warnings.append(_unfit(name, axis, curves[name], corr.lag_times, t_min, k * lam))
        eta = kappa = (math.nan, math.nan)
        if elastic:
            eta = _coefficient(transverse, 2 * nu0 / (k * k * v0))
            kappa = _coefficient(heat, 2 * nu0 * (dim - 1) / (dim * k * k * v0))
        out.append(
            AxisModes(
                axis=axis,
                side=float(side),
                k=k,
                k_lambda=k * lam,
                structure_factors=statics,
                structure_factors_ideal=ideal,
                correlations=normed,
                transverse_decay=transverse,
                heat_decay=heat,
                eta_star=eta[0],
                eta_star_err=eta[1],
                kappa_star=kappa[0],
                kappa_star_err=kappa[1],
            )
        )
    return out, warnings


def _unfit(name: str, axis: int, curves: np.ndarray, lag_times: np.ndarray, t_min: float, k_lambda: float) -> str:
    """Why the decay rate of mode ``name`` along ``axis`` is null."""
    what = f"the {name} decay rate along {'xyz'[axis]} (k lambda = {k_lambda:.3g}) is null: "
    if curves.shape[0] < 2:
        return what + "the jackknife needs at least 2 replicas"
    with np.errstate(invalid="ignore", divide="ignore"):
        value, _ = normalised(curves)
    if not np.isfinite(value[0]):
        return what + "no sample of the modes in the averaging window"
    return what + (
        f"fewer than 2 lags from t = {t_min:.3g} ({FIT_START:g} mean free times) to where C(t)/C(0) falls below "
        f"{FIT_FLOOR:g} (the mode decays within its kinetic start, or the lags end first: more --lags, a longer box)"
    )


def predicted_error(disc: geometry.Discretisation) -> dict[str, float] | None:
    """The relative errors of the transport coefficients, "eta" and "kappa", that the discretisation error laws
    predict for the box's ``disc`` (``jaxdsmc.geometry.Box.discretisation``: ``jaxdsmc.geometry.error_law``, the
    published hard-sphere laws and the derived ones of the disks); None where they are not finite (no measured
    temperature). The one place where a command turns the laws into its JSON."""
    error = {"eta": float(disc.viscosity_error), "kappa": float(disc.conductivity_error)}
    return error if all(math.isfinite(e) for e in error.values()) else None


def _at(box: geometry.Box, dim: int, temperature) -> geometry.Discretisation | None:
    """``box.discretisation`` at ``temperature`` (None where it is not a measured temperature > 0)."""
    if temperature is None or not math.isfinite(temperature) or temperature <= 0:
        return None
    return replace(box, temperature=float(temperature)).discretisation(dim)


def discretisation(box: geometry.Box, dim: int, particles: int, temperature, final_temperature) -> Discretisation:
    """The ``Discretisation`` of a resolved ``box`` (``Box.discretisation``): the time step at the measured
    temperature and at the final one (NaN where not measured), the errors predicted at the measured one."""
    at, final = _at(box, dim, temperature), _at(box, dim, final_temperature)
    cells = [float(c) for c in box.discretisation(dim).cell_over_lambda]
    return Discretisation(
        cell_over_lambda=cells,
        dt_over_tau=math.nan if at is None else float(at.dt_over_tau),
        dt_over_tau_final=math.nan if final is None else float(final.dt_over_tau),
        particles_per_cell=particles / box.n_cells,
        predicted_error=None if at is None else predicted_error(at),
    )


def coarse_warnings(disc: Discretisation) -> list[str]:
    """Warnings for a coarse discretisation (DSMC users run coarse on purpose: a warning, not a refusal): cells
    larger than a mean free path, time steps longer than a mean free time, fewer than ``FEW_PER_CELL``
    particles per cell; each with the predicted error."""
    error = disc.predicted_error
    said = (
        "no predicted error (no measured temperature)"
        if error is None
        else "the error laws predict " + ", ".join(f"{v:+.2%} in {k}" for k, v in error.items())
    )
    out = []
    wide = [f"{'xyz'[a]} ({c:.3g} lambda)" for a, c in enumerate(disc.cell_over_lambda) if c > 1]
    if wide:
        out.append(f"cells larger than a mean free path along {', '.join(wide)}: {said}")
    steps = [s for s in (disc.dt_over_tau, disc.dt_over_tau_final) if math.isfinite(s)]
    if steps and max(steps) > 1:
        out.append(f"time step of {max(steps):.3g} mean free times, longer than one: {said}")
    if disc.particles_per_cell < FEW_PER_CELL:
        out.append(
            f"{disc.particles_per_cell:.3g} particles per cell on average, fewer than {FEW_PER_CELL:g}: the pairs that "
            "share a cell collide again and again within a step, a bias the error laws do not include (measured: "
            'T_st 21% high at 0.62 per cell, 2.2% at 7.8, alpha = 0.8; docs/box.md, "Particles per cell")'
        )
    return out
