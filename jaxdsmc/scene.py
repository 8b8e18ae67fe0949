"""A scene is the static description of a simulation; ``Params`` holds its continuous parameters.

Static structure (dimension, N, replicas, dtype, which effects and observables) decides what is compiled;
changing it recompiles. The continuous parameters (alpha, omega0) are traced arrays, so sweeps over them
vmap in one compiled call and gradients flow through them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import jax
import jax.numpy as jnp
import numpy as np

from jaxdsmc import _validate
from jaxdsmc._validate import BadInput
from jaxdsmc.defaults import DTYPES
from jaxdsmc.geometry import Box
from jaxdsmc.restitution import LAWS, Constant

#: Default candidate slots per step as a fraction of the particles drawn (2K/N). The steps are exact
#: (conflicting candidates are deferred, see ``jaxdsmc.dynamics``); the fraction trades the share of
#: deferred slots (about 2K/N) against the fixed cost of a step.
DEFAULT_DRAW_FRACTION = 0.1
#: The longest fold, in candidates per particle: a sweep's random draws are made in one batch ahead of its
#: steps, so their memory grows with the fold (16 N candidates: about 40 times the velocities' memory).
MAX_FOLD_CANDIDATES = 16
#: Time dependences of the uniform shear flow (``Scene.shear``; docs/shear.md): the rate a_st in the steady
#: representation is constant ("constant": the anti-drag-thermostatted or, without streaming, the plain steady
#: shear flow), or constant in the cooling frame ("cooling": a_st = a exp(omega0 (t - t_on))).
SHEAR_MODES = ("constant", "cooling")


@dataclass(frozen=True)
class Scene:
    """Static configuration of a homogeneous DSMC simulation of inelastic hard disks or spheres.

    Parameters
    ----------
    dim : {2, 3}
        Disks (2) or spheres (3).
    particles : int
        Particles per replica, N >= 2.
    replicas : int
        Independent replicas run in parallel (vmap, sharded over devices), R >= 1.
    dtype : {"float32", "float64"}
        Precision of the velocities. Accumulators are always float64.
    streaming : bool
        Accelerating streaming dV/dt = omega0 V between collisions (Eq. 14 of the seed paper), the steady
        representation of the homogeneous cooling state. Without it the gas cools freely.
    pairs : int, optional
        Candidate slots per step, K in [1, N // 2]. Default ``round(DEFAULT_DRAW_FRACTION * N / 2)``.
        A step collides the candidates that share no particle with an earlier one and defers the others
        to the next step, which keeps the sequence of collisions that of serial DSMC.
    steps_per_fold : int, optional
        Steps between folds (the O(N) pass that applies the deferred streaming scale, removes the
        centre-of-mass velocity and recomputes the majorant), in [1, 16 N // K] (``MAX_FOLD_CANDIDATES``).
        Default ``ceil(N / K)``.
    observables : tuple
        Observable objects (see ``jaxdsmc.observables``); only these are computed.
    score : bool
        Accumulate the log-probability of the accept/reject decisions (for score-function gradients).
    shear : {None, "constant", "cooling"}
        Uniform shear flow u_x = a y (x the flow, y the gradient): between collisions the peculiar velocities
        stream as dV_x/dt = -a_st(t) V_y, with a_st = ``Params.shear`` from ``Params.shear_start`` on, constant
        or constant in the cooling frame (a_st = a exp(omega0 (t - t_on))); see ``jaxdsmc.dynamics``. None
        (default): no shear, and nothing of it is computed.
    restitution : law
        The restitution law (``jaxdsmc.restitution``): ``Constant()`` (default) or ``Exponential()``,
        whose traced parameters are fields of ``Params``. A law without a steady representation refuses
        ``streaming``.
    box : Box, optional
        A periodic box with positions, cells and a time step (``jaxdsmc.geometry.Box``, dynamics in
        ``jaxdsmc.box``; docs/box.md). None (default): the homogeneous gas, one cell without positions.
        With a box, ``steps_per_fold`` is the box's ``sample_steps`` (the time steps of a sweep; the box folds
        after every step), ``pairs`` is unused, and shear and score are not available.
    heat_force : bool
        The heat-flux force of docs/heat_response.md: at every fold each particle gets the impulse
        (epsilon dt / 2) (<V V_x> - V_x V), epsilon = ``Params.heat``, dt the real time since the last fold
        (``jaxdsmc.dynamics.heat_kick``). False (default): nothing of it is computed. Not with shear or a box.
    """

    dim: int = 2
    particles: int = 10_000
    replicas: int = 1
    dtype: str = "float32"
    streaming: bool = False
    pairs: int | None = None
    steps_per_fold: int | None = None
    observables: tuple = field(default=())
    score: bool = False
    shear: str | None = None
    restitution: object = Constant()
    box: Box | None = None
    heat_force: bool = False

    def __post_init__(self):
        if not jax.config.jax_enable_x64:
            raise BadInput(
                "jaxdsmc needs float64 in JAX (times, energies and accumulators): call jaxdsmc.configure() first, "
                "before anything imports JAX"
            )
        _validate.choice("dim", self.dim, (2, 3))
        n = _validate.integer("particles", self.particles, 2)
        object.__setattr__(self, "dim", int(self.dim))  # (20.0 or np.int64(20) are stored as the int 20)
        object.__setattr__(self, "particles", n)
        object.__setattr__(self, "replicas", _validate.integer("replicas", self.replicas, 1))
        _validate.choice("dtype", self.dtype, DTYPES)
        k = self.pairs
        if k is None:
            k = min(max(1, round(DEFAULT_DRAW_FRACTION * n / 2)), n // 2)
        k = _validate.integer("pairs", k, 1, n // 2)
        f = self.steps_per_fold
        # a sweep's draws are made in one batch: at most MAX_FOLD_CANDIDATES N candidates between two folds
        f = math.ceil(n / k) if f is None else _validate.integer("steps_per_fold", f, 1, MAX_FOLD_CANDIDATES * n // k)
        object.__setattr__(self, "pairs", k)
        object.__setattr__(self, "steps_per_fold", f)
        object.__setattr__(self, "observables", tuple(self.observables))
        object.__setattr__(self, "streaming", bool(self.streaming))
        object.__setattr__(self, "score", bool(self.score))
        object.__setattr__(self, "heat_force", bool(self.heat_force))
        if self.heat_force and (self.shear is not None or self.box is not None):
            raise BadInput(
                "heat_force: the heat-flux force acts on the homogeneous gas without shear (a heat flux by force "
                "beside a shear or in a box is no response the force was derived for; docs/heat_response.md)"
            )
        if self.shear is not None:
            _validate.choice("shear", self.shear, SHEAR_MODES)
        if self.restitution not in LAWS.values():
            raise BadInput(f"restitution must be one of the laws {', '.join(LAWS)}, got {self.restitution!r}")
        if self.box is not None:
            self._resolve_box()
        if self.streaming and not self.restitution.steady:
            raise BadInput(
                f"restitution: the {self.restitution.name} law has no steady representation (alpha depends on "
                "the impact speed, so the cooling state does not scale); use it without streaming"
            )

    def _resolve_box(self) -> None:
        if not isinstance(self.box, Box):
            raise BadInput(f"box must be a jaxdsmc.Box or None, got {self.box!r}")
        if self.shear is not None or self.score:
            raise BadInput("box: a box scene has no shear and no score (use the homogeneous scene for those)")
        box = self.box.resolve(self.dim, self.particles)
        allowed = box_observables()
        for obs in self.observables:
            if not isinstance(obs, allowed):
                names = ", ".join(t.__name__ for t in allowed)
                raise BadInput(f"observables: a box scene computes {names}, got {type(obs).__name__}")
            if hasattr(obs, "check_box"):
                obs.check_box()
        object.__setattr__(self, "box", box)
        object.__setattr__(self, "steps_per_fold", box.sample_steps)

    @property
    def beta(self) -> float:
        """Integral of Theta(s.g)(s.g) over the unit vectors s, divided by |g|: 2 (disks), pi (spheres)."""
        return 2.0 if self.dim == 2 else math.pi

    @property
    def jnp_dtype(self):
        return jnp.dtype(self.dtype)

    @property
    def uniforms_per_pair(self) -> int:
        """Acceptance plus direction: 1 + 1 (disks) or 1 + 2 (spheres)."""
        return self.dim

    def replace(self, **changes) -> Scene:
        fields = {k: getattr(self, k) for k in self.__dataclass_fields__}
        fields.update(changes)
        return Scene(**fields)


def box_observables() -> tuple:
    """The observable types a box scene computes: the averages, the trace and the flux correlations (which read
    only the state's energy, time and velocities; ``FluxCorrelation.check_box`` says which of its settings) and
    the box's own (``jaxdsmc.modes``, ``jaxdsmc.waves``)."""
    from jaxdsmc.correlations import FluxCorrelation
    from jaxdsmc.modes import Modes
    from jaxdsmc.observables import StationaryAverages, TemperatureTrace
    from jaxdsmc.waves import ModeTrace

    return (StationaryAverages, TemperatureTrace, FluxCorrelation, Modes, ModeTrace)


def _checkable(x) -> bool:
    # Tracers, vmap axis specs and pytree sentinels pass through unflattening unchecked; concrete jax
    # arrays are values like NumPy's, except those spread over several processes (not readable here).
    if isinstance(x, jax.Array):
        return not isinstance(x, jax.core.Tracer) and x.is_fully_addressable
    return isinstance(x, (int, float, str, bytes, list, tuple, np.ndarray, np.generic))


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Params:
    """Continuous parameters, traced: restitution ``alpha`` in [0, 1], streaming rate ``omega0`` >= 0, the
    speed scale ``g_c`` > 0 of the exponential restitution law (``jaxdsmc.restitution``; alpha is then
    alpha_inf; unused by the constant law), and the shear rate ``shear`` >= 0 that a shearing scene
    (``Scene.shear``) switches on at the time ``shear_start`` >= 0 (the rate a_st(t_on) of the steady
    representation; unused without shear), and the amplitude ``heat`` (epsilon, any real: its sign is the
    force's direction, in units 1/l) of the heat-flux force of a scene with ``heat_force`` (unused without it).

    Each may be an array; walkers of one run may have different values (a sweep).
    """

    alpha: jax.Array | float
    omega0: jax.Array | float = 0.0
    g_c: jax.Array | float = 1.0
    shear: jax.Array | float = 0.0
    shear_start: jax.Array | float = 0.0
    heat: jax.Array | float = 0.0

    def __post_init__(self):
        checks = (
            ("alpha", self.alpha, 0.0, 1.0, False),
            ("omega0", self.omega0, 0.0, None, False),
            ("shear", self.shear, 0.0, None, False),
            ("shear_start", self.shear_start, 0.0, None, False),
        )
        for name, value, lo, hi, lo_open in checks + (
            ("g_c", self.g_c, 0.0, None, True),
            ("heat", self.heat, None, None, False),
        ):
            if _checkable(value):
                for v in np.ravel(np.asarray(value, dtype=object)):
                    _validate.real(name, v, lo, hi, lo_open=lo_open)
