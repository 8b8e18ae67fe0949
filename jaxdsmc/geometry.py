"""The periodic box of a spatial scene (``Scene(box=Box(...))``): its sides, its grid of cells, its time step,
and the mean free path and time that set their defaults (docs/box.md). The dynamics is ``jaxdsmc.box``."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from jaxdsmc import _validate
from jaxdsmc._validate import BadInput

#: Default cell side and time step, in mean free paths lambda and mean free times tau_c of the Maxwellian at the
#: reference temperature: the error laws (``error_law``) predict 0.71% (disks) and 0.57% (spheres) in eta there.
DEFAULT_CELL = 0.2
DEFAULT_STEP = 0.2
#: The default cells hold at least this many particles on average: with fewer, the pairs that share a cell
#: collide again and again within a step (docs/box.md, "Particles per cell").
MIN_PER_CELL = 10
#: The longest time step accepted, in mean free times at the reference temperature (coarser than 1 is warned).
MAX_STEP = 100.0
#: Default simulated time between two samples of the modes (one sweep), in mean free times.
DEFAULT_SAMPLE = 1.0


@dataclass(frozen=True)
class ErrorLaw:
    """Relative errors of the viscosity and the thermal conductivity that DSMC's cell size and time step
    give, eta(dx, dt) / eta - 1 = a_x (dx / lambda)^2 + a_t (dt / tau_c)^2 (likewise kappa), to leading order,
    dx the cell side along the gradient, eta the Chapman-Enskog value.

    ``predicted_law``: spheres, the cell-size terms of F. J. Alexander, A. L. Garcia and B. J. Alder, Phys.
    Fluids 10, 1540 (1998), 16 / (45 pi) and 32 / (225 pi); the time-step terms of N. G. Hadjiconstantinou, Phys.
    Fluids 12, 2634 (2000) (Eqs. 19, 20: 16 / (75 pi) and 64 / (675 pi) per (dt v_mp / lambda)^2, here per
    (dt / tau_c)^2, a factor pi / 4). Disks: the same two arguments for d = 2 (docs/box.md, "Discretisation
    errors"; derived for this project, not published): pi / 24 and pi / 96 in the cell size, 1 / 12 and 1 / 48 in
    the time step. ``error_law``, what the box reports: the measured coefficients where they differ from these
    (docs/box.md, "Discretisation errors"; benchmarks/validation/box_error_laws.py).
    """

    viscosity_cell: float
    viscosity_step: float
    conductivity_cell: float
    conductivity_step: float

    def viscosity(self, cell_over_lambda: float, dt_over_tau: float) -> float:
        return self.viscosity_cell * cell_over_lambda**2 + self.viscosity_step * dt_over_tau**2

    def conductivity(self, cell_over_lambda: float, dt_over_tau: float) -> float:
        return self.conductivity_cell * cell_over_lambda**2 + self.conductivity_step * dt_over_tau**2


def predicted_law(dim: int) -> ErrorLaw:
    """The published (spheres) and derived (disks) error law of ``dim`` (see ``ErrorLaw``)."""
    if dim == 2:
        return ErrorLaw(math.pi / 24, 1 / 12, math.pi / 96, 1 / 48)
    return ErrorLaw(16 / (45 * math.pi), 4 / 75, 32 / (225 * math.pi), 16 / 675)


#: The coefficients measured to differ from ``predicted_law`` by more than 3 standard errors (docs/box.md,
#: "Discretisation errors"; benchmarks/validation/box_error_laws.py), at the smallest k measured (k lambda = 0.139;
#: the coefficients fall with k): eta's cell coefficient, 0.0939 +- 0.0035 for disks (three measurements at
#: k lambda = 0.139 and 0.28 combined) and 0.0896 +- 0.0050 for spheres (against pi / 24 = 0.131 and
#: 16 / (45 pi) = 0.113), and kappa's for spheres, 0.0319 +- 0.0043 (against 32 / (225 pi) = 0.0453; for disks
#: 0.0259 +- 0.0042 against pi / 96 = 0.0327, 1.6 errors: kept).
MEASURED = {2: {"viscosity_cell": 0.0939}, 3: {"viscosity_cell": 0.0896, "conductivity_cell": 0.0319}}


def error_law(dim: int) -> ErrorLaw:
    """The discretisation error law the box reports (see ``ErrorLaw``): ``predicted_law`` with the coefficients
    of ``MEASURED`` in place of the predicted ones."""
    return replace(predicted_law(dim), **MEASURED[dim])


def mean_free_path(dim: int) -> float:
    """lambda = <|v|> / nu_c = l / (sqrt(2) beta) of the elastic Maxwellian, in units l (docs/box.md)."""
    return 1 / (math.sqrt(2) * (2.0 if dim == 2 else math.pi))


def mean_speed(dim: int, temperature: float) -> float:
    """<|v|> of the Maxwellian at ``temperature``: sqrt(pi T / 2) (disks), sqrt(8 T / pi) (spheres)."""
    return math.sqrt(math.pi * temperature / 2) if dim == 2 else math.sqrt(8 * temperature / math.pi)


def mean_free_time(dim: int, temperature: float) -> float:
    """tau_c = 1 / nu_c = lambda / <|v|> of the Maxwellian at ``temperature``, in units l / v0(T(0))."""
    return mean_free_path(dim) / mean_speed(dim, temperature)


@dataclass(frozen=True)
class Box:
    """A periodic box with a grid of cells and a time step: the spatial scene (``Scene(box=...)``).

    Parameters
    ----------
    sides : tuple of float
        Side lengths L_a in units l = 1 / (n sigma^(d-1)), one per axis (d of them), each > 0: a long thin
        slab needs only its long axis long.
    cells : tuple of int, optional
        Cells per axis, each in [1, 2**20], at most 2**26 in all; default the fewest cells of side at most
        ``DEFAULT_CELL`` lambda, or, where these would hold fewer than ``MIN_PER_CELL`` particles on average,
        the most cells that hold at least that many (cells of side (V MIN_PER_CELL / N)^(1/d) or larger).
    dt : float, optional
        Time step in units l / v0(T(0)), in (0, ``MAX_STEP`` tau_c]; default ``DEFAULT_STEP`` tau_c at the
        reference temperature.
    sample_steps : int, optional
        Steps per sweep (the spacing of the modes' samples and the runner's unit), in [1, 10**6]; default the
        steps of about ``DEFAULT_SAMPLE`` tau_c.
    temperature : float
        Reference temperature of the defaults (the initial one, or T_st of a steady representation), > 0.
    waves : tuple of Wave
        Hydrodynamic waves imposed on the initial state (``jaxdsmc.waves``; docs/box.md, "Imposed waves"); none
        by default (a box without waves draws its initial state as before).
    """

    sides: tuple
    cells: tuple | None = None
    dt: float | None = None
    sample_steps: int | None = None
    temperature: float = 0.5
    waves: tuple = ()

    def resolve(self, dim: int, particles: int | None = None) -> Box:
        """This box with its defaults filled in for ``dim`` (and, given ``particles``, default cells holding at
        least ``MIN_PER_CELL`` particles on average), every value checked (``BadInput``)."""
        sides = self.sides
        if not isinstance(sides, (tuple, list)) or len(sides) != dim:
            raise BadInput(f"box sides must be {dim} lengths (one per axis), got {sides!r}")
        sides = tuple(_validate.real("box side", s, 0.0, 1e9, lo_open=True) for s in sides)
        t_ref = _validate.real("box temperature", self.temperature, 0.0, 1e30, lo_open=True)
        lam, tau = mean_free_path(dim), mean_free_time(dim, t_ref)
        if self.cells is None:
            n_cells = tuple(max(1, math.ceil(s / (DEFAULT_CELL * lam) - 1e-9)) for s in sides)
            if particles is not None and math.prod(n_cells) * MIN_PER_CELL > particles:
                side = (math.prod(sides) * MIN_PER_CELL / particles) ** (1 / dim)
                n_cells = tuple(max(1, math.floor(s / side + 1e-9)) for s in sides)
        elif not isinstance(self.cells, (tuple, list)) or len(self.cells) != dim:
            raise BadInput(f"box cells must be {dim} integers (one per axis), got {self.cells!r}")
        else:
            n_cells = tuple(_validate.integer("box cells", c, 1, 2**20) for c in self.cells)
        if math.prod(n_cells) > 2**26:
            raise BadInput(f"box cells must be at most 2**26 in all, got {math.prod(n_cells)} ({n_cells})")
        # a step of more than MAX_STEP mean free times collides each particle that often with frozen positions
        # (no DSMC), and its collision rounds grow with it without bound
        dt_max = MAX_STEP * tau
        dt = DEFAULT_STEP * tau if self.dt is None else _validate.real("box dt", self.dt, 0.0, dt_max, lo_open=True)
        steps = self.sample_steps
        steps = max(1, round(DEFAULT_SAMPLE * tau / dt)) if steps is None else steps
        steps = _validate.integer("box sample_steps", steps, 1, 10**6)
        from jaxdsmc import waves

        waves_ = waves.check_all(self.waves, dim)
        return Box(sides=sides, cells=n_cells, dt=dt, sample_steps=steps, temperature=t_ref, waves=waves_)

    @property
    def n_cells(self) -> int:
        return math.prod(self.cells)

    @property
    def volume(self) -> float:
        return math.prod(self.sides)

    @property
    def cell_sides(self) -> tuple:
        return tuple(s / c for s, c in zip(self.sides, self.cells, strict=True))

    def discretisation(self, dim: int) -> Discretisation:
        """The cell sides in mean free paths, the time step in mean free times (at ``temperature``) and the
        errors of eta and kappa that the error law predicts for them (the largest cell side)."""
        lam, tau = mean_free_path(dim), mean_free_time(dim, self.temperature)
        cell = tuple(c / lam for c in self.cell_sides)
        step = self.dt / tau
        law = error_law(dim)
        return Discretisation(cell, step, law.viscosity(max(cell), step), law.conductivity(max(cell), step))


@dataclass(frozen=True)
class Discretisation:
    """A box's cell sides over lambda, its time step over tau_c, and the predicted relative errors of eta and
    kappa (``error_law``)."""

    cell_over_lambda: tuple
    dt_over_tau: float
    viscosity_error: float
    conductivity_error: float
