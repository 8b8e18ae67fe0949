"""The runner: many walkers (parameter points x replicas) in parallel, in compiled chunks of sweeps.

Walkers are vmapped and, when JAX sees several devices, sharded over them with ``jax.shard_map`` (on a
CPU, ``jaxdsmc`` asks XLA for one host device per core when it is imported before JAX). The host loop
calls one compiled chunk after another until every walker has passed the requested time; a progress bar
appears for runs longer than a few seconds. An interrupt (Ctrl-C) ends the run after the last finished
chunk, which is kept. The randomness of a walker is a function of (seed, walker, sweep) only, so the
result does not depend on the chunking or the number of devices, and the same seed reproduces it bitwise
(to the last bit: with the same number of walkers per device, which XLA vectorises over, and the same
number of sweeps, which the wall-time cap of a chunk can change past ``time``). Over several processes
(``jaxdsmc.distributed``) the walkers are sharded over the devices of all of them.
"""

from __future__ import annotations

import functools
import math
import sys
import time as _time
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from jaxdsmc import _host, _validate, distributed, dynamics
from jaxdsmc.scene import Params, Scene
from jaxdsmc.state import State

AXIS = "walkers"


@dataclass
class Run:
    """A finished (or interrupted) run.

    ``states`` holds the final state of every walker as NumPy arrays with a leading walker axis of length
    points * replicas, ordered (point, replica); ``params`` has one value per parameter point.
    """

    scene: Scene
    params: Params
    seed: int
    time: float
    window: tuple[np.ndarray, np.ndarray]
    states: State
    sweeps: int
    wall_time: float
    compile_time: float
    interrupted: bool

    @property
    def points(self) -> int:
        return int(np.size(self.params.alpha))

    def per_point(self, x) -> np.ndarray:
        """Reshape a per-walker array (walkers, ...) to (points, replicas, ...)."""
        x = np.asarray(x)
        return x.reshape(self.points, self.scene.replicas, *x.shape[1:])


def _walker_params(params: Params) -> tuple[Params, int]:
    alpha, omega0 = np.broadcast_arrays(
        np.atleast_1d(np.asarray(params.alpha, np.float64)),
        np.atleast_1d(np.asarray(params.omega0, np.float64)),
    )
    if alpha.ndim != 1:
        raise ValueError(f"alpha and omega0 must be scalars or 1-D arrays, got shape {alpha.shape}")
    return Params(alpha=alpha.copy(), omega0=omega0.copy()), alpha.size


def _mesh(walkers: int) -> Mesh:
    return Mesh(np.array(distributed.mesh_devices(walkers)), (AXIS,))


@functools.lru_cache(maxsize=32)
def _chunk_fn(scene: Scene, mesh: Mesh, cpu_kernels: bool):
    """Compiled: ``n`` sweeps of every walker, from sweep number ``sweep0``; both traced, so one
    compilation serves every chunk length and every parameter value. Cached per (scene, mesh, the
    kernels' route ``_host.cpu_kernels()``, which tracing reads)."""

    def one(state, params, key_data, sweep0, n):
        key = jax.random.wrap_key_data(key_data)

        def body(i, st):
            return dynamics.sweep(scene, jax.random.fold_in(key, sweep0 + i), st, params)[0]

        return lax.fori_loop(jnp.uint32(0), n, body, state)

    batched = jax.vmap(one, in_axes=(0, 0, 0, None, None))
    spec = P(AXIS)
    sharded = jax.shard_map(batched, mesh=mesh, in_specs=(spec, spec, spec, P(), P()), out_specs=spec, check_vma=False)
    return jax.jit(sharded, donate_argnums=0)


@functools.lru_cache(maxsize=32)
def _init_fn(scene: Scene, directional):
    def one(key_data, temperature, settings):
        key = jax.random.wrap_key_data(key_data)
        return dynamics.init(scene, key, temperature=temperature, directional=directional, settings=settings)

    return jax.jit(jax.vmap(one, in_axes=(0, None, 0)))


def simulate(
    scene: Scene,
    params: Params,
    *,
    time: float,
    seed: int = 0,
    window: tuple | None = None,
    speed=None,
    temperature: float = 0.5,
    directional: tuple[float, ...] | None = None,
    progress: bool = True,
    chunks: int = 100,
    monitor=None,
    monitor_every: float = 10.0,
) -> Run:
    """Run every walker from a Maxwellian at ``temperature`` until real time ``time``.

    Parameters
    ----------
    scene : Scene
    params : Params
        Scalars, or 1-D arrays for a sweep: each point gets ``scene.replicas`` replicas.
    time : float
        Real time to reach (units l / v0(T(0)) for the default T(0) = 1/2).
    seed : int
        Seed of all the randomness of the run.
    window : (start, end), optional
        Time window of the averaging observables, scalars or one value per point; default (0, time).
    speed : float or array, optional
        Expected thermal speed per point (scale of the speed bins); default sqrt(2 temperature).
    progress : bool
        Show a progress bar on stderr when the run lasts more than a few seconds.
    chunks : int
        Aim for about this many compiled chunks (progress and interrupt granularity).
    monitor : callable, optional
        ``monitor(run) -> bool`` on the run so far, every ``monitor_every`` seconds of wall time or 5% of
        ``time``, whichever comes first; the run stops early when it returns True (for example once an
        error bar is small enough).
    """
    t_end = _validate.real("time", time, 0.0, lo_open=True)
    seed = _validate.integer("seed", seed, 0, 2**63 - 1)
    temperature = _validate.real("temperature", temperature, 0.0, lo_open=True)
    pparams, points = _walker_params(params)
    window = (0.0, t_end) if window is None else window
    window = tuple(np.broadcast_to(np.asarray(w, np.float64), (points,)).copy() for w in window)
    if not np.all((0 <= window[0]) & (window[0] < window[1])):
        raise ValueError(f"window must satisfy 0 <= start < end, got {window}")
    speed = np.broadcast_to(np.asarray(math.sqrt(2 * temperature) if speed is None else speed, np.float64), (points,))
    walkers = points * scene.replicas
    wparams = jax.tree.map(lambda x: np.repeat(x, scene.replicas), pparams)
    mesh = _mesh(walkers)
    sharding = NamedSharding(mesh, P(AXIS))
    key_data = jax.random.key_data(jax.random.split(jax.random.key(seed), walkers))

    start = _time.perf_counter()
    rep = lambda x: np.repeat(x, scene.replicas)  # noqa: E731
    settings = {"start": rep(window[0]), "end": rep(window[1]), "speed": rep(speed)}
    states = _init_fn(scene, directional)(key_data, temperature, settings)
    states, wp, kd = distributed.put((states, wparams, key_data), sharding)
    chunk = _chunk_fn(scene, mesh, _host.cpu_kernels())
    states = chunk(states, wp, kd, jnp.uint32(0), jnp.uint32(1))  # compiles; one sweep
    reached = float(jnp.min(states.time))
    compile_time = _time.perf_counter() - start

    from tqdm.auto import tqdm

    bar = tqdm(
        total=t_end,
        delay=3.0,
        disable=not (progress and distributed.is_main()),
        file=sys.stderr,
        leave=False,
        bar_format="{l_bar}{bar}| t = {n:.1f} / {total:g} [{elapsed}<{remaining}]",
    )
    done, interrupted = 1, False
    bar.update(min(reached, t_end))

    def result(states_now) -> Run:
        return Run(
            scene=scene,
            params=pparams,
            seed=seed,
            time=min(float(np.min(states_now.time)), t_end),
            window=window,
            states=states_now,
            sweeps=done,
            wall_time=_time.perf_counter() - start,
            compile_time=compile_time,
            interrupted=interrupted,
        )

    checked, timer = _time.perf_counter(), start  # the first sweep ran with the compilation: a safe first pace
    timed, checked_at = 0, t_end / 20
    try:
        while reached < t_end:
            due = _time.perf_counter() - checked > monitor_every or reached >= checked_at
            if monitor is not None and distributed.agree(due):
                if distributed.agree(bool(monitor(result(distributed.gather(states))))):
                    break
                checked, checked_at = _time.perf_counter(), reached + t_end / 20
            # sweeps to the end at the slowest walker's pace so far, at most about a chunk's share of the
            # run and about two seconds of wall time (progress, monitor and interrupt stay responsive)
            per_sweep = max(reached, 1e-300) / done
            wall_per_sweep = (_time.perf_counter() - timer) / max(done - timed, 1)
            n = max(
                1,
                min(
                    math.ceil((t_end - reached) / per_sweep * 1.02),
                    math.ceil(t_end / chunks / per_sweep),
                    math.ceil(2.0 / max(wall_per_sweep, 1e-9)),
                ),
            )
            n = distributed.agree(n)  # process 0's wall time decides: every process runs the same chunks
            timer, timed = _time.perf_counter(), done
            states = chunk(states, wp, kd, jnp.uint32(done), jnp.uint32(n))
            done += n
            new = min(float(jnp.min(states.time)), t_end)
            bar.update(new - reached)
            reached = new
    except KeyboardInterrupt:
        if distributed.processes() > 1:  # the others may be a chunk ahead or behind: no common state to keep
            raise
        interrupted = True
    finally:
        bar.close()
    return result(distributed.gather(states))
