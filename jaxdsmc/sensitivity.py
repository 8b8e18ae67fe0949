"""Parameter sensitivities of DSMC averages: the pathwise tangent plus the score of the accept/reject decisions.

The randomness of a run is the uniform candidate pairs, the directions s (neither depends on a parameter
theta) and the accept/reject decisions, Bernoulli with p = |g| / g_max. With the pairs and directions
fixed and the decisions frozen, every quantity of the run is a continuous, piecewise smooth function of
theta (positions in time included), provided the observable is continuous in time: the observables here
interpolate linearly across each step (in the serial sequence the step's collisions are spread over its
duration). The decisions then contribute the score, the sum over decisions of d log p / d theta, with
p = |g|/g_max for an accept and 1 - |g|/g_max for a reject (``Scene(score=True)`` accumulates log p). So

    d E[A] / d theta = E[ dA/dtheta (decisions frozen) + (A - b) * score ]                       (1)

for any baseline b independent of the replica (the leave-one-out mean over the other replicas here; the
score has mean zero, so b only lowers the variance). Forward mode (``jax.jvp``) carries the tangents of
several parameters alongside one primal run, with O(1) memory in the horizon (a reverse-mode horizon would
store every step). Cf. the adjoint DSMC of Yang, Silantyev and Caflisch (J. Comput. Phys. 2021), whose
rejection step adds the same score term.

A sensitivity run is a run of ``runner.simulate`` whose walkers carry their tangents (the kernel
``TangentSweep``): the same loop, stops, checkpoints and processes as any run.

- Finite horizon (free cooling from a theta-independent Maxwellian): ``Trace`` records the interpolated
  T(t) on a grid with the score up to each grid time, and the integrals of T and a2 in time blocks.
- Stationary averages (docs/physics.md, "Gradients through DSMC"): d<A>/dtheta is the limit over a window tau
  of (1) for A at the end of the window, with the tangent and the score started at zero at its beginning.
  The truncation bias decays with the relaxation of the gas (rate omega0 for T in the steady
  representation); the variance grows with tau. ``Windows`` runs back-to-back windows (each from a fold;
  one time origin per window, many per run): the tangents restart at zero at each window start and A is
  the average over the last ``slice`` of the window.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, replace

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from jaxdsmc import _validate, dynamics, runner
from jaxdsmc._validate import BadInput
from jaxdsmc.analysis import Unmeasurable
from jaxdsmc.observables import fourth_cumulant, sum4, sum4_rows
from jaxdsmc.results import Sensitivity
from jaxdsmc.scene import Params, Scene
from jaxdsmc.state import ObservationWindow, State, pytree

F64 = jnp.float64


def _integral(t0, t1, y0, y1, a, b):
    """Integral over [a, b] of the line through (t0, y0), (t1, y1), restricted to the step [t0, t1]."""
    lo, hi = jnp.clip(a, t0, t1), jnp.clip(b, t0, t1)
    dt = jnp.where(t1 > t0, t1 - t0, 1.0)
    at = lambda t: y0 + (t - t0) / dt * (y1 - y0)  # noqa: E731
    return (hi - lo) * (at(lo) + at(hi)) / 2


@pytree
class TraceRecords:
    """What a ``Trace`` records, the leaves whose tangents ``simulate`` returns: T and the log-probability of
    the decisions at the grid points (points,), the integrals of (T, a2) over the blocks (2, blocks) and the
    log-probability at the last fold."""

    temperature: jax.Array
    trace_log_prob: jax.Array
    blocks: jax.Array
    log_prob: jax.Array


@pytree
class TraceCarry:
    """The carry of ``Trace``: sum_i |u_i|^4 kept current, the grid times, the next grid point, the grid points
    a step crossed beyond ``per_step`` (``overflow``), the window [start, end) and the ``records``."""

    sum4: jax.Array
    grid: jax.Array
    next: jax.Array
    overflow: jax.Array
    start: jax.Array
    end: jax.Array
    records: TraceRecords


@pytree
class WindowRecords:
    """What ``Windows`` records, the leaves whose tangents survive a window's restart: per window the averages
    of (T, a2) (2, capacity) and the log-probability at its end (capacity,); the log-probability at the last
    fold."""

    values: jax.Array
    window_log_prob: jax.Array
    log_prob: jax.Array


@pytree
class WindowsCarry:
    """The carry of ``Windows``: sum_i |u_i|^4 kept current, the span [first, last] where windows may lie, the
    running window's start t0, whether one runs and whether it restarted at the last fold, its integrals
    ``acc`` of (T, a2) over its last slice, the windows completed and the ``records``."""

    sum4: jax.Array
    first: jax.Array
    last: jax.Array
    t0: jax.Array
    running: jax.Array
    restart: jax.Array
    acc: jax.Array
    count: jax.Array
    records: WindowRecords


@dataclass(frozen=True)
class _Interpolated:
    """Shared part: T and a2 at both ends of each step, a2 from sum |u|^4 kept current in O(K) per step."""

    def step_rows(self, scene, before, after) -> dict:
        return sum4_rows(before, after)

    def _ends(self, scene, carry, before, after, params, pairs):
        omega0 = jnp.asarray(params.omega0, F64)
        s4 = carry.sum4 + pairs.sums["sum4"][0]
        y0 = jnp.stack([dynamics.temperature(scene, before, omega0), fourth_cumulant(scene, carry.sum4, before.energy)])
        y1 = jnp.stack([dynamics.temperature(scene, after, omega0), fourth_cumulant(scene, s4, after.energy)])
        return y0, y1, s4

    def on_fold(self, scene, carry, state, params):
        records = replace(carry.records, log_prob=state.log_prob)
        return replace(carry, sum4=sum4(state.velocities), records=records)


@dataclass(frozen=True)
class Trace(_Interpolated):
    """Finite horizon: T(t) on the grid t_g = g end / (points - 1), or at t_g = f_g end for the increasing
    ``fractions`` f_g in [0, 1] (then ``points`` is their number), linearly interpolated across the steps,
    with the log-probability of the decisions up to each t_g; the integrals of T and a2 over ``blocks``
    equal blocks of [start, end]; the log-probability at the last fold."""

    points: int = 201
    blocks: int = 100
    per_step: int = 4
    fractions: tuple[float, ...] | None = None

    def __post_init__(self):
        if self.fractions is not None:
            f = np.asarray(self.fractions, np.float64)
            if f.ndim != 1 or f.size < 2 or np.any(np.diff(f) <= 0) or f[0] < 0 or f[-1] > 1:
                raise BadInput("fractions must increase strictly within [0, 1], at least 2 of them")
            object.__setattr__(self, "points", int(f.size))

    def grid(self) -> np.ndarray:
        """The record times over the window end, t_g / end, shape (points,)."""
        if self.fractions is None:
            return np.arange(self.points) / (self.points - 1)
        return np.asarray(self.fractions, np.float64)

    def init(self, scene, state, settings: ObservationWindow) -> TraceCarry:
        nan = jnp.full((self.points,), jnp.nan, F64)
        records = TraceRecords(
            temperature=nan, trace_log_prob=nan, blocks=jnp.zeros((2, self.blocks), F64), log_prob=state.log_prob
        )
        return TraceCarry(
            sum4=sum4(state.velocities),
            grid=settings.end * jnp.asarray(self.grid(), F64),
            next=jnp.zeros((), jnp.int32),
            overflow=jnp.zeros((), jnp.int32),
            start=settings.start,
            end=settings.end,
            records=records,
        )

    def on_step(self, scene, carry, before, after, info, params, pairs):
        y0, y1, sum4 = self._ends(scene, carry, before, after, params, pairs)
        t0, t1 = before.time, after.time
        idx = carry.next + jnp.arange(self.per_step, dtype=jnp.int32)
        tg = carry.grid.at[idx].get(mode="fill", fill_value=jnp.inf)
        hit = tg < t1
        value = y0[0] + (jnp.clip(tg, t0, t1) - t0) / jnp.where(t1 > t0, t1 - t0, 1.0) * (y1[0] - y0[0])

        def rec(record, x):
            old = record.at[idx].get(mode="fill", fill_value=jnp.nan)
            return record.at[idx].set(jnp.where(hit, x, old), mode="drop")

        length = (carry.end - carry.start) / self.blocks
        first = jnp.floor((t0 - carry.start) / length).astype(jnp.int32)
        records = carry.records
        blocks = records.blocks
        for b in (first, first + 1):  # a step is shorter than a block
            a = carry.start + b * length
            part = _integral(t0, t1, y0, y1, a, a + length)
            blocks = blocks.at[:, b].add(jnp.where((b >= 0) & (b < self.blocks), part, 0.0), mode="drop")
        nxt = carry.next + jnp.sum(hit, dtype=jnp.int32)
        missed = carry.grid.at[nxt].get(mode="fill", fill_value=jnp.inf) < t1
        records = replace(
            records,
            temperature=rec(records.temperature, value),
            trace_log_prob=rec(records.trace_log_prob, jnp.broadcast_to(after.log_prob, idx.shape)),
            blocks=blocks,
        )
        return replace(carry, sum4=sum4, next=nxt, overflow=carry.overflow + missed, records=records)


#: Most windows a ``Windows`` run records per walker (each one holds T, a2 and a log-probability, with their
#: tangents): a window far shorter than the relaxation time 1/omega0 only adds truncation bias.
MAX_WINDOWS = 100_000


@dataclass(frozen=True)
class Windows(_Interpolated):
    """Stationary averages: back-to-back windows of real duration ``window`` / omega0, each starting at a
    fold from ``settings["start"]`` on and ending before ``settings["end"]``; per window the averages of T
    and a2 over its last ``slice`` / omega0 and the log-probability at the first fold after its end. At most
    ``capacity`` windows (``simulate`` sets it to the windows the run can complete, at most ``MAX_WINDOWS``).
    slice > 0, window >= slice, capacity >= 1.

    1/omega0 is the relaxation time of T in the steady representation (docs/physics.md, "Steady representation"),
    which sets the truncation bias of a window: see ``benchmarks/validation/sensitivity_window.py`` for the measurement
    behind the defaults.
    """

    window: float = 6.0
    slice: float = 1.0
    capacity: int = 64

    def __post_init__(self):
        slice_ = _validate.real("slice", self.slice, 0.0, lo_open=True)
        window = _validate.real("window (at least the slice)", self.window, slice_)
        object.__setattr__(self, "window", window)
        object.__setattr__(self, "slice", slice_)
        object.__setattr__(self, "capacity", _validate.integer("capacity", self.capacity, 1))

    def init(self, scene, state, settings: ObservationWindow) -> WindowsCarry:
        records = WindowRecords(
            values=jnp.zeros((2, self.capacity), F64),
            window_log_prob=jnp.zeros((self.capacity,), F64),
            log_prob=state.log_prob,
        )
        return WindowsCarry(
            sum4=sum4(state.velocities),
            first=settings.start,
            last=settings.end,
            t0=jnp.zeros((), F64),
            running=jnp.zeros((), bool),
            restart=jnp.zeros((), bool),
            acc=jnp.zeros((2,), F64),
            count=jnp.zeros((), jnp.int32),
            records=records,
        )

    def _lengths(self, params):
        # the window is a fixed length of time: the derivative is not taken through it
        omega0 = lax.stop_gradient(jnp.asarray(params.omega0, F64))
        return self.window / omega0, self.slice / omega0

    def on_step(self, scene, carry, before, after, info, params, pairs):
        y0, y1, sum4 = self._ends(scene, carry, before, after, params, pairs)
        window, slice_ = self._lengths(params)
        end = carry.t0 + window
        part = _integral(before.time, after.time, y0, y1, end - slice_, end)
        return replace(carry, sum4=sum4, acc=carry.acc + jnp.where(carry.running, part, 0.0))

    def on_fold(self, scene, carry, state, params):
        carry = super().on_fold(scene, carry, state, params)
        window, slice_ = self._lengths(params)
        ended = carry.running & (state.time >= carry.t0 + window)
        i = jnp.where(ended, carry.count, self.capacity)  # out of range: dropped
        values = carry.records.values.at[:, i].set(carry.acc / slice_, mode="drop")
        scores = carry.records.window_log_prob.at[i].set(state.log_prob, mode="drop")
        count = carry.count + ended
        running = carry.running & ~ended
        # a new window where one fits before the end of the averaging window and in the records
        room = (state.time >= carry.first) & (state.time + window <= carry.last) & (count < self.capacity)
        restart = ~running & room
        return replace(
            carry,
            t0=jnp.where(restart, state.time, carry.t0),
            running=running | restart,
            restart=restart,
            acc=jnp.where(restart, 0.0, carry.acc),
            count=count,
            records=replace(carry.records, values=values, window_log_prob=scores),
        )


@dataclass
class SensitivityRun:
    """A finished run with the tangents of its sensitivity observable, one per parameter of ``wrt``: ``records``
    (``TraceRecords`` or ``WindowRecords``), each array (points, R, ...), and ``tangents``, of the same type,
    each array (points, R, len(wrt), ...); ``run.states`` holds the engine's states (the primal run)."""

    run: runner.Run
    wrt: tuple[str, ...]
    records: TraceRecords | WindowRecords
    tangents: TraceRecords | WindowRecords


def _partition(state):
    """Flat leaves of ``state``, the indices of its float leaves and which of them are records."""
    with_path, treedef = jax.tree_util.tree_flatten_with_path(state)
    leaves = [leaf for _, leaf in with_path]
    floats = [i for i, leaf in enumerate(leaves) if jnp.issubdtype(leaf.dtype, jnp.inexact)]
    records = [any(getattr(k, "name", None) == "records" for k in with_path[i][0]) for i in floats]
    return leaves, treedef, floats, records


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class TangentState:
    """A walker of a sensitivity run: the engine's ``state`` and, for each float leaf of it (in the order of
    ``jax.tree.leaves``), its tangents with respect to the parameters of ``wrt``, (len(wrt), *leaf.shape)."""

    state: State
    tangents: tuple


@dataclass(frozen=True)
class TangentSweep(runner.Sweep):
    """The runner's kernel (``runner.Sweep``) of a sensitivity run: a sweep with the tangents of ``wrt``
    (forward mode, one primal sweep shared by the directions). At a window restart (``Windows``) the
    tangents restart at zero, except the records'."""

    wrt: tuple[str, ...]

    def init(self, states: State) -> TangentState:
        leaves, _, floats, _ = _partition(states)
        shape = lambda x: (x.shape[0], len(self.wrt), *x.shape[1:])  # noqa: E731
        return TangentState(states, tuple(jnp.zeros(shape(leaves[j]), leaves[j].dtype) for j in floats))

    def step(self, scene: Scene, key: jax.Array, walker: TangentState, params: Params) -> TangentState:
        index = next(i for i, o in enumerate(scene.observables) if isinstance(o, _Interpolated))
        basis, zero = np.eye(len(self.wrt)), np.zeros(len(self.wrt))
        names = [f.name for f in dataclasses.fields(Params)]
        dparams = Params(**{k: jnp.asarray(basis[self.wrt.index(k)] if k in self.wrt else zero) for k in names})
        leaves, treedef, floats, records = _partition(walker.state)

        def f(fl, p):
            full = list(leaves)
            for j, x in zip(floats, fl, strict=True):
                full[j] = x
            out = jax.tree_util.tree_leaves(dynamics.sweep(scene, key, treedef.unflatten(full), p)[0])
            return [out[j] for j in floats], out

        fl = [leaves[j] for j in floats]
        jvp = lambda t, dp: jax.jvp(f, (fl, params), (t, dp), has_aux=True)  # noqa: E731
        _, tangents, out = jax.vmap(jvp, out_axes=(None, 0, None))(list(walker.tangents), dparams)
        new = treedef.unflatten(out)
        restart = getattr(new.observables[index], "restart", jnp.zeros((), bool))
        tangents = tuple(t if r else jnp.where(restart, 0.0, t) for t, r in zip(tangents, records, strict=True))
        return TangentState(new, tangents)

    def state(self, walker: TangentState) -> State:
        return walker.state


def simulate(
    scene: Scene,
    params: Params,
    *,
    wrt: tuple[str, ...],
    time: float,
    seed: int = 0,
    window: tuple | None = None,
    observable=None,
    progress: bool = True,
    chunks: int = 10,
    checkpoint: str | os.PathLike | None = None,
    checkpoint_every: float = 60.0,
) -> SensitivityRun:
    """Run every walker as ``runner.simulate`` does (the same random numbers for the same seed; the same
    loop, with the kernel ``TangentSweep``) and carry the tangents with respect to the ``Params`` fields
    ``wrt``.

    ``observable``: a ``Trace`` (default) or ``Windows``; ``window``: its (start, end) in real time, as in
    ``runner.simulate`` (an end past ``time`` is ``time``). The scene's own observables are replaced by it,
    and the decisions are scored. ``chunks``, ``checkpoint``, ``checkpoint_every``: as in
    ``runner.simulate`` (a checkpoint holds the tangents too, and a resumed run ends bitwise as the
    uninterrupted one); fewer chunks by default than there, as in the loop this replaced: a chunk also lasts
    at most about 2 s of wall time, and each costs a host round trip (100 chunks made a 5-s run 10% slower
    than 10, benchmarks/performance/gradient_cost.py's steady scene at N = 100).
    """
    names = [f.name for f in dataclasses.fields(Params)]
    wrt = (wrt,) if isinstance(wrt, str) else tuple(wrt)  # wrt="alpha" is one name, not five letters
    for name in wrt:
        _validate.choice("wrt", name, tuple(names))
    if not wrt or len(set(wrt)) != len(wrt):
        raise BadInput(f"wrt must name at least one Params field, each once, got {wrt!r}")
    t_end = _validate.real("time", time, 0.0, lo_open=True)
    observable = Trace() if observable is None else observable
    pparams, points = runner._walker_params(params)
    lo, hi = (0.0, t_end) if window is None else window
    lo = runner._per_point("window start", lo, points, 0.0, False)
    hi = np.minimum(np.asarray(hi, np.float64), t_end)  # (nan stays nan: refused by the runner)
    if isinstance(observable, Windows):  # room for every window the run can complete
        if np.any(pparams.omega0 <= 0):
            raise BadInput("omega0 must be > 0 for stationary windows (they last window / omega0)")
        most = float(np.max((hi - lo) * pparams.omega0 / observable.window))
        if most >= MAX_WINDOWS:
            raise BadInput(
                f"window: {observable.window:g} / omega0 makes {most:.3g} windows of the averaging window, more than "
                f"the {MAX_WINDOWS} that the records hold; use a longer window (default {Windows.window:g})"
            )
        observable = dataclasses.replace(observable, capacity=max(int(most), 0) + 1)
    run = runner.simulate(
        scene.replace(score=True, observables=(observable,)),
        params,
        time=t_end,
        seed=seed,
        window=(lo, hi),
        progress=progress,
        chunks=chunks,
        checkpoint=checkpoint,
        checkpoint_every=checkpoint_every,
        kernel=TangentSweep(wrt),
    )
    walkers = run.states
    run = dataclasses.replace(run, states=walkers.state)
    flags = _partition(walkers.state)[3]
    stored = walkers.state.observables[0].records
    tangents = jax.tree.structure(stored).unflatten(
        [run.per_point(t) for t, record in zip(walkers.tangents, flags, strict=True) if record]
    )
    return SensitivityRun(run=run, wrt=wrt, records=jax.tree.map(run.per_point, stored), tangents=tangents)


def _leave_one_out(x: np.ndarray) -> np.ndarray:
    """Mean over the other replicas (axis 0): a baseline independent of each replica's own score."""
    return (np.sum(x, axis=0, keepdims=True) - x) / (x.shape[0] - 1)


def score_terms(value: np.ndarray, tangent: np.ndarray, score: np.ndarray) -> np.ndarray:
    """Per-replica terms of Eq. (1): ``tangent + (value - b) * score`` with the leave-one-out baseline b.

    ``value``: (R, ...); ``tangent``, ``score``: (R, len(wrt), ...). Needs R >= 2.
    """
    if value.shape[0] < 2:
        raise BadInput("replicas must be at least 2 for a sensitivity (the baseline and the error bars)")
    return tangent + (value - _leave_one_out(value))[:, None] * score


def trace_derivative(srun: SensitivityRun, point: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """dE[T(t_g)]/dtheta on the grid of a ``Trace``: times (G,), value and standard error (len(wrt), G)."""
    from jaxdsmc.analysis import mean_sem

    times, terms = trace_terms(srun, point)
    value, err = mean_sem(terms)
    return times, value, err


def trace_terms(srun: SensitivityRun, point: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The grid times (G,) of a ``Trace`` and the per-replica terms of Eq. (1) for dE[T(t_g)]/dtheta,
    (R, len(wrt), G): their mean is the derivative, their scatter its noise."""
    obs = srun.run.scene.observables[0]
    if np.any(srun.run.states.observables[0].overflow > 0):
        raise Unmeasurable(
            "particles: the trace grid is finer than the collision steps of so few particles "
            "(a step crosses several grid points); use more particles or fewer trace points"
        )
    rec, tan = srun.records, srun.tangents
    terms = score_terms(rec.temperature[point], tan.temperature[point], tan.trace_log_prob[point])
    return obs.grid() * float(srun.run.window[1][point]), terms


def jackknife(fn, *per_replica: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """fn of the replica means (axis 0 of each argument) and its jackknife standard error."""
    full = np.asarray(fn(*(x.mean(axis=0) for x in per_replica)))
    r = per_replica[0].shape[0]
    loo = np.stack([np.asarray(fn(*((x.sum(axis=0) - x[i]) / (r - 1) for x in per_replica))) for i in range(r)])
    return full, np.sqrt((r - 1) / r * np.sum((loo - loo.mean(axis=0)) ** 2, axis=0))


def window_terms(srun: SensitivityRun, point: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per replica, from the windows of a ``Windows`` run: the window averages of (T, a2) (R, 2), the mean
    over the windows of the terms of Eq. (1) (R, len(wrt), 2), and the windows completed (R,)."""
    count = srun.run.per_point(srun.run.states.observables[0].count)[point]
    if np.any(count < 1):
        raise BadInput("a replica completed no window: run longer than the transient plus one window")
    value, tangent = srun.records.values[point], srun.tangents.values[point]  # (R, 2, W), (R, P, 2, W)
    means, terms = window_score_terms(value, tangent, srun.tangents.window_log_prob[point], count)
    return means, terms, count


def window_score_terms(
    value: np.ndarray, tangent: np.ndarray, score: np.ndarray, count: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (1) over windows: per replica, the mean over its first ``count`` windows of the values (R, Q) and of
    the terms ``tangent + (value - b) * score`` (R, P, Q), b the mean value of the other replicas' windows.

    ``value``: (R, Q, W), Q observables in W windows; ``tangent``: (R, P, Q, W), P parameters; ``score``: (R, P,
    W), the log-probability of the decisions of each window; ``count``: (R,), each at least 1 (the windows
    beyond it are ignored)."""
    valid = np.arange(value.shape[-1])[None, :] < count[:, None]  # (R, W)
    sums = np.sum(np.where(valid[:, None], value, 0.0), axis=-1)  # (R, 2)
    others = (sums.sum(axis=0) - sums) / (count.sum() - count)[:, None]  # leave-one-replica-out baseline
    terms = tangent + (value - others[..., None])[:, None] * score[:, :, None, :]
    terms = np.where(valid[:, None, None], terms, 0.0).sum(axis=-1) / count[:, None, None]
    return sums / count[:, None], terms


def stationary_derivatives(srun: SensitivityRun, point: int = 0) -> dict:
    """d<A>/dtheta of the stationary T_st, zeta0 = 2 omega0 / v0_st (Eq. 10 of the seed paper) and a2,
    each a dict {parameter: (value, error)}; errors by the jackknife over replicas."""
    values, terms, _ = window_terms(srun, point)
    omega0 = float(srun.run.params.omega0[point])
    out = {"temperature": {}, "zeta0": {}, "a2": {}}
    for j, name in enumerate(srun.wrt):
        out["temperature"][name] = jackknife(lambda d: d, terms[:, j, 0])
        out["a2"][name] = jackknife(lambda d: d, terms[:, j, 1])
        # zeta0 = 2 omega0 / sqrt(2 T): d ln zeta0 = d omega0 / omega0 - dT / (2 T)
        own = 1.0 / omega0 if name == "omega0" else 0.0
        zeta = lambda t, d, own=own: 2 * omega0 / np.sqrt(2 * t) * (own - d / (2 * t))  # noqa: E731
        out["zeta0"][name] = jackknife(zeta, values[:, 0], terms[:, j, 0])
    return out


def _entry(value_err) -> dict:
    value, err = (float(np.asarray(x)) for x in value_err)
    return {"value": None if math.isnan(value) else value, "err": None if math.isnan(err) else err}


def _run_keys(run: runner.Run) -> dict:
    return {"interrupted": run.interrupted, "resumed_at": run.resumed_at, "wall_time_s": run.wall_time}


def check_replicas(scene: Scene) -> None:
    """The estimators of a derivative need 2 replicas at least: the leave-one-out baseline and the error bars (as
    ``--sensitivity`` on the command line)."""
    if not isinstance(scene, Scene):
        raise BadInput(f"scene must be a jaxdsmc.Scene, got {type(scene).__name__}")
    if scene.replicas < 2:
        raise BadInput(
            f"replicas: a sensitivity needs at least 2 replicas (the baseline and the error bars), got {scene.replicas}"
        )


def steady(
    scene: Scene,
    alpha: float,
    omega0: float,
    *,
    time: float,
    transient: float,
    seed: int = 0,
    window: float = Windows.window,
    progress: bool = True,
    **run_options,
) -> Sensitivity:
    """The sensitivities of the steady T_st, zeta0 (Eq. 10) and a2 with respect to alpha and omega0, with the
    windows used: a ``results.Sensitivity`` (``d.temperature["alpha"].value``, ``.err``; the ``sensitivity``
    entry of ``jaxdsmc steady --sensitivity --sensitivity-method score``). ``window``: the windows' length in
    units of 1/omega0, at least 1 (the slice they average over). ``run_options`` go to ``simulate``
    (``chunks``, ``checkpoint``, ``checkpoint_every``)."""
    check_replicas(scene)
    obs = Windows(window=window)
    srun = simulate(
        scene.replace(streaming=True),
        Params(alpha=alpha, omega0=omega0),
        wrt=("alpha", "omega0"),
        time=time,
        seed=seed,
        window=(transient, time),
        observable=obs,
        progress=progress,
        **run_options,
    )
    d = stationary_derivatives(srun)
    count = srun.run.per_point(srun.run.states.observables[0].count)[0]
    return Sensitivity.build(
        {
            **{k: {p: _entry(v[p]) for p in v} for k, v in d.items()},
            "estimator": "pathwise tangent + score of the decisions, forward mode, windows restarted at zero",
            "window_omega0": obs.window,
            "slice_omega0": obs.slice,
            "windows": int(count.sum()),
            **_run_keys(srun.run),
        }
    )


def _haff_slope_weights(times: np.ndarray) -> np.ndarray:
    """w with slope = w . y of the least-squares line through (times, y)."""
    x = times - times.mean()
    return x / np.sum(x * x)


def cool(
    scene: Scene,
    alpha: float,
    *,
    time: float,
    transient: float,
    seed: int = 0,
    g_c: float = 1.0,
    trace_points: int = 201,
    progress: bool = True,
    **run_options,
) -> Sensitivity:
    """The sensitivities of free cooling from a Maxwellian (finite horizon): the temperature trace, the
    Haff-fit zeta0 (constant law: zeta0 = sqrt(2) x slope of T^(-1/2) over t >= ``transient``, the fit of
    ``jaxdsmc.analysis.haff_fit`` applied to the mean trace) and the time-averaged a2 over
    [transient, time], with respect to the law's parameters: a ``results.Sensitivity`` (the ``sensitivity``
    entry of ``jaxdsmc cool --sensitivity``). ``run_options``: as for ``steady``."""
    check_replicas(scene)
    wrt = scene.restitution.parameters
    obs = Trace(points=trace_points)
    srun = simulate(
        scene.replace(streaming=False),
        Params(alpha=alpha, g_c=g_c),
        wrt=wrt,
        time=time,
        seed=seed,
        observable=obs,
        progress=progress,
        **run_options,
    )
    rec, tan = srun.records, srun.tangents
    times, value, err = trace_derivative(srun)
    out = {"temperature_trace": {}, "a2": {}}
    temps = rec.temperature[0]
    terms = score_terms(temps, tan.temperature[0], tan.trace_log_prob[0])  # (R, P, G)
    length = time / obs.blocks
    first = int(np.searchsorted(np.arange(obs.blocks) * length, transient - 1e-12 * time))
    a2 = rec.blocks[0][:, 1, first:].sum(-1) / ((obs.blocks - first) * length)
    da2 = tan.blocks[0][:, :, 1, first:].sum(-1) / ((obs.blocks - first) * length)
    a2_terms = score_terms(a2, da2, tan.log_prob[0])
    sel = times >= transient
    weights = _haff_slope_weights(times[sel])
    if scene.restitution.steady:
        out["zeta0"] = {}
    for j, name in enumerate(wrt):
        out["temperature_trace"][name] = {
            "times": times.tolist(),
            "value": value[j].tolist(),
            "err": [None if math.isnan(e) else float(e) for e in err[j]],
        }
        out["a2"][name] = _entry(jackknife(lambda d: d, a2_terms[:, j]))
        if scene.restitution.steady:
            fit = lambda t, d: math.sqrt(2) * np.sum(weights * -0.5 * t[sel] ** -1.5 * d[sel])  # noqa: E731
            out["zeta0"][name] = _entry(jackknife(fit, temps, terms[:, j]))
    out |= {"estimator": "pathwise tangent + score of the decisions, forward mode", **_run_keys(srun.run)}
    return Sensitivity.build(out)
