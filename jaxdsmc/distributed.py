"""Runs over many processes and hosts, on JAX's own distributed runtime (``jax.distributed``).

Every process runs the same program; the walkers are sharded over the devices of all processes, which
exchange only what the host loop needs: per chunk of sweeps, the walkers' times and process 0's chunk
length (so that every process calls the same compiled chunks), and at the end (or when a monitor looks)
the walkers' states, gathered to every process. A walker's randomness is a function of (seed, walker,
its sweep count) alone, so the numbers are those of one process with the same walker count. Process 0
alone prints and writes result files; checkpoints are written by every process (its shard) and process
0 (the metadata): ``save_checkpoint``.

On CPUs the cross-process collectives are Gloo's (``jax_cpu_collectives_implementation``, JAX's default).
A failure in one process ends all of them: a collective with a dead peer raises, and the coordination
service's heartbeats (``HEARTBEAT_S``) catch a process that stops answering; the runtime then aborts the
others itself. ``supervise`` runs the command in a child process (``as_worker``) so that such an abort, like any other
failure, ends in one line on stderr and a non-zero exit code rather than the runtime's log. The child hands its
error line to the supervisor (``fail``), which prints it or, if the child died first, its own: exactly one line
even when the runtime's abort races the child's own report of the same failure.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import jax
import numpy as np
from jax.experimental import multihost_utils

from jaxdsmc import checkpoint
from jaxdsmc._validate import BadInput

#: Seconds without a heartbeat after which the coordination service declares a process dead.
HEARTBEAT_S = 10
#: Seconds that processes wait for each other at start-up (a batch scheduler may start them apart).
STARTUP_S = 300
#: In the child that ``supervise`` starts: the file descriptors of its Python stdout and stderr and of the
#: pipe that takes its error line to the supervisor. ``JAXDSMC_RUNTIME_LOG=1`` shows the runtime's own log.
WORKER_ENV, LOG_ENV = "JAXDSMC_WORKER", "JAXDSMC_RUNTIME_LOG"
_label, _joined, _report = "this process", False, None


def initialize(coordinator: str | None = None, num_processes: int | None = None, process_id: int | None = None) -> None:
    """Join a multi-process run: ``jax.distributed.initialize`` with jaxdsmc's failure timeouts.

    With all three arguments None, JAX detects the cluster (Slurm, Open MPI, ...). Must be called before
    JAX computes anything.
    """
    jax.distributed.initialize(
        coordinator,
        num_processes,
        process_id,
        initialization_timeout=STARTUP_S,
        heartbeat_timeout_seconds=HEARTBEAT_S,
    )
    global _label, _joined
    _label, _joined = f"process {jax.process_index()} of {jax.process_count()}", True


def joined() -> bool:
    """Whether this process is part of a multi-process run (``initialize`` was called)."""
    return _joined


def processes() -> int:
    return jax.process_count()


def is_main() -> bool:
    """True in process 0 (and in a single-process run): the one that reports and writes."""
    return jax.process_index() == 0


def mesh_devices(walkers: int) -> list:
    """The devices that the walkers are sharded over: the same number m from every process, m as large as
    the local devices allow with walkers divisible by m * processes, ordered by process so that each
    process holds one contiguous block of walkers."""
    p = jax.process_count()
    if walkers % p:
        raise BadInput(f"walkers (points x replicas = {walkers}) must be a multiple of the {p} processes")
    m = max(k for k in range(1, jax.local_device_count() + 1) if walkers % (k * p) == 0)
    by_process = sorted(jax.devices(), key=lambda d: (d.process_index, d.id))
    return [d for i in range(p) for d in [e for e in by_process if e.process_index == i][:m]]


def local_rows(sharding, walkers: int) -> slice:
    """The walkers (rows of the walker axis) that this process's devices hold: one contiguous block."""
    rows = [i[0].indices(walkers) for i in sharding.addressable_devices_indices_map((walkers,)).values()]
    return slice(min(r[0] for r in rows), max(r[1] for r in rows))


def put(tree, sharding):
    """Global arrays sharded by ``sharding`` from the full arrays of the walker axis, which every process
    holds: each process contributes the rows of its own devices."""
    if jax.process_count() == 1:
        return jax.device_put(tree, sharding)

    def one(x):
        x = np.asarray(x)
        return jax.make_array_from_process_local_data(sharding, x[local_rows(sharding, len(x))], x.shape)

    return jax.tree.map(one, tree)


def _first_row(shard) -> int:
    return shard.index[0].start or 0


def shards(tree):
    """NumPy copies of this process's rows of (global) arrays sharded along their first axis."""
    return jax.tree.map(
        lambda x: np.concatenate(
            [np.asarray(s.data) for s in sorted(x.addressable_shards, key=lambda s: s.index[0].start)]
        ),
        tree,
    )


def gather(tree):
    """NumPy copies of (global) arrays on every process."""
    if jax.process_count() == 1:
        return jax.device_get(tree)
    return multihost_utils.process_allgather(tree, tiled=True)


def agree(value):
    """Process 0's ``value`` (a bool, an int or a float) on every process: decisions that depend on wall
    time, and what process 0 read from a checkpoint."""
    if jax.process_count() == 1:
        return value
    dtype = np.float64 if isinstance(value, float) else np.int64  # a sum with the others' zeros: not bool
    return type(value)(multihost_utils.broadcast_one_to_all(np.asarray(value, dtype)))


def save_checkpoint(path, settings: dict, states, progress: dict, generation: int) -> None:
    """Save a run (``jaxdsmc.checkpoint``). Over several processes each saves its shard of the walkers to
    ``PATH.I-of-P.G`` (two generations G = 0, 1, alternating, so that the previous one survives a crash
    in the middle of a save), and once all have, process 0 saves the metadata to PATH: the settings
    (with the layout), the progress and the generation.

    ``generation``: a counter of saves whose parity is G; after a resume it must continue from the
    loaded one (``load_checkpoint`` returns it), so that the next save writes the generation that is
    not the live one."""
    if jax.process_count() == 1:
        checkpoint.save(path, settings, jax.device_get(states), progress)
        return
    g = generation % 2
    checkpoint.save(_shard(path, g), _shard_settings(settings), shards(states), progress)
    agree(0)  # every shard is written
    if is_main():
        checkpoint.save(path, _layout(settings), {}, progress | {"generation": g})


def load_checkpoint(path, settings: dict, states, sharding):
    """The (full, host) ``states`` with this process's rows from the checkpoint at ``path`` and the
    progress, or None if there is none; see ``save_checkpoint``. Over several processes the progress has
    the loaded (live) ``generation``. Raises ``checkpoint.CheckpointError``."""
    if jax.process_count() == 1:
        return checkpoint.load(path, settings, states)
    meta = checkpoint.load(path, _layout(settings), {}) if is_main() else None
    g = agree(-1 if meta is None else int(meta[1]["generation"]))
    if g < 0:
        return None
    sweeps = agree(0 if meta is None else int(meta[1]["sweeps"]))
    rows = local_rows(sharding, len(jax.tree.leaves(states)[0]))  # any pytree of walkers
    like = jax.tree.map(lambda x: np.asarray(x)[rows], states)
    loaded = checkpoint.load(_shard(path, g), _shard_settings(settings), like)
    if loaded is None or int(loaded[1]["sweeps"]) != sweeps:
        raise checkpoint.CheckpointError(
            f"checkpoint {os.fspath(path)!r}: the shard {_shard(path, g)!r} of this process is missing or "
            f"from another sweep than process 0's metadata: remove the checkpoint files to start afresh"
        )

    def merge(full, mine):
        full = np.array(full)
        full[rows] = mine
        return full

    return jax.tree.map(merge, states, loaded[0]), loaded[1] | {"generation": g}


def _layout(settings: dict) -> dict:
    return settings | {"processes": jax.process_count(), "devices": len(jax.devices())}


def _shard_settings(settings: dict) -> dict:
    return _layout(settings) | {"process": jax.process_index()}


def _shard(path, generation: int) -> str:
    return f"{os.fspath(path)}.{jax.process_index()}-of-{jax.process_count()}.{generation}"


def as_worker() -> bool:
    """In the child of ``supervise``: point Python's stdout and stderr at the supervisor's (the runtime
    keeps file descriptors 1 and 2). Returns whether this process is such a child."""
    fds = os.environ.get(WORKER_ENV)
    if fds is None:
        return False
    global _report
    out, err, _report = (int(f) for f in fds.split(","))
    sys.stdout = open(out, "w", buffering=1, closefd=False)  # noqa: SIM115 (the process's stdout)
    sys.stderr = open(err, "w", buffering=1, closefd=False)  # noqa: SIM115
    parent = os.getppid()

    def orphaned():  # the supervisor was killed: do not run on without it
        while os.getppid() == parent:
            time.sleep(1.0)
        fail("its supervising process is gone")

    threading.Thread(target=orphaned, daemon=True).start()
    return True


def fail(message: str, code: int = 1) -> None:
    """End this process at once with one line on stderr, skipping the runtime's shutdown barrier (which
    would wait for, and then report on, the processes that are gone). In the child of ``supervise`` the line
    goes to the supervisor in one write (atomic on a pipe): if the runtime aborts this process a moment
    later for the same lost peer, the supervisor still prints this line alone, not a second one."""
    line = f"\rjaxdsmc: error: {_label}: {message}\n"  # \r: over a progress bar
    sys.stdout.flush()
    sys.stderr.flush()
    if _report is not None:
        try:
            os.write(_report, line.encode())
            os._exit(code)
        except OSError:  # the supervisor is gone
            pass
    sys.stderr.write(line)
    sys.stderr.flush()
    os._exit(code)


def supervise(argv: list[str], label: str) -> int:
    """Run ``python -m jaxdsmc.cli argv`` as a child and return its exit code; if the child dies from a
    signal (the runtime aborts a process whose peers or coordinator are gone), say so in one line.

    The child's Python output goes to our stdout and stderr; its file descriptors 1 and 2, where the
    runtime writes its log, are discarded (``JAXDSMC_RUNTIME_LOG=1``: shown). Its error line (``fail``)
    comes through a pipe and is printed here, whatever killed the child afterwards.
    """
    show = os.environ.get(LOG_ENV) == "1"
    report, theirs = os.pipe()
    ours = (os.dup(sys.stdout.fileno()), os.dup(sys.stderr.fileno()), theirs)  # stdout, stderr, report
    quiet = None if show else subprocess.DEVNULL
    child = subprocess.Popen(
        [sys.executable, "-m", "jaxdsmc.cli", *argv],
        env=dict(os.environ, **{WORKER_ENV: ",".join(map(str, ours))}),
        stdout=quiet,
        stderr=quiet,
        pass_fds=ours,
    )
    for fd in ours:
        os.close(fd)
    forward = lambda sig, _frame: child.send_signal(sig)  # noqa: E731
    signal.signal(signal.SIGTERM, forward)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a terminal's Ctrl-C reaches the child directly
    code = child.wait()
    os.set_blocking(report, False)  # the child is gone: what it reported is in the pipe
    try:
        said = os.read(report, 65536).decode(errors="replace")
    except BlockingIOError:
        said = ""
    os.close(report)
    if said:
        sys.stderr.write(said)
        sys.stderr.flush()
        return code if code > 0 else 1
    if code < 0:
        name = signal.Signals(-code).name
        print(
            f"\rjaxdsmc: error: {label} ended by {name}: another process failed (or did not start within "
            f"{STARTUP_S} s) or the coordinator was lost (set {LOG_ENV}=1 to see the JAX runtime's log)",
            file=sys.stderr,
        )
        return 1
    return code
