"""Checkpoints: everything a run carries, so that a killed run resumes and ends bitwise as if never stopped.

A checkpoint is one ``.npz`` file (NumPy's zip of arrays, read with ``allow_pickle=False``: no pickle):
the flattened leaves of the walkers' state pytree (velocities, counters, the carries of the observables)
and a JSON header with the layout version, the settings that define the run and their hash, the tree
structure with every leaf's shape and dtype, and the host loop's progress (sweeps done, simulated time
reached, the next monitor time). The keys are not stored: they are a function of the seed (in the
settings), and the randomness of a sweep is a function of (seed, walker, the walker's own sweep count),
which the state holds. The file is written atomically (``jaxdsmc._io.write_atomic``: temporary file,
fsync, rename), so a kill leaves the previous checkpoint or the new one, never a partial one; the zip's
CRC-32 of every member catches a damaged file.

``load`` refuses, with a one-line ``CheckpointError`` (bad input: a ``_validate.BadInput``) that says which,
a checkpoint made with other settings (naming the settings that differ), one with another layout version,
and a corrupt or foreign file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
import zipfile

import jax
import numpy as np

from jaxdsmc import _io
from jaxdsmc._validate import BadInput

#: Version of the stored layout; bump it whenever ``State``, an observable's carry or the progress changes.
LAYOUT = 4  # 4: the observables carry typed pytrees (3: a2 integrated in real time, sum4 in the carry)
FORMAT = "jaxdsmc-checkpoint"


class CheckpointError(BadInput):
    """A checkpoint that cannot be used for this run (other settings, other layout, corrupt): the user
    chooses another path or removes it."""


def describe(x):
    """A JSON-ready, canonical description of a setting: dataclasses (scenes, observables) by type and
    compared fields, arrays as lists."""
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        fields = {f.name: describe(getattr(x, f.name)) for f in dataclasses.fields(x) if f.compare}
        return {"type": type(x).__name__, **fields}
    if isinstance(x, dict):
        return {str(k): describe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [describe(v) for v in x]
    if isinstance(x, (np.ndarray, np.generic, jax.Array)):
        return describe(np.asarray(x).tolist())
    if isinstance(x, float):
        return repr(x)  # exact, and inf / nan stay valid JSON
    if callable(x):  # the functions of a spec (e.g. a flux of ``FluxCorrelation``), by qualified name
        return f"{getattr(x, '__module__', '')}.{getattr(x, '__qualname__', type(x).__name__)}"
    return x


def _hash(settings: dict) -> str:
    return hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()


def save(path: str | os.PathLike, settings: dict, states, progress: dict) -> None:
    """Write the run's ``states`` (a pytree of arrays) and ``progress`` (JSON-ready) to ``path`` atomically.

    ``settings``: what defines the run, from ``describe`` (checked by ``load``).
    """
    leaves, treedef = jax.tree.flatten(states)
    leaves = [np.asarray(x) for x in leaves]
    header = {
        "format": FORMAT,
        "layout": LAYOUT,
        "settings_hash": _hash(settings),
        "settings": settings,
        "tree": str(treedef),
        "leaves": [[list(x.shape), x.dtype.str] for x in leaves],
        "progress": progress,
    }
    buf = io.BytesIO()
    blob = np.frombuffer(json.dumps(header).encode(), np.uint8)
    np.savez(buf, header=blob, **{f"leaf{i}": x for i, x in enumerate(leaves)})
    _io.write_atomic(path, buf.getvalue())


def _corrupt(path, why) -> CheckpointError:
    return CheckpointError(f"checkpoint {os.fspath(path)!r} is corrupt or not a jaxdsmc checkpoint ({why})")


def load(path: str | os.PathLike, settings: dict, like) -> tuple[object, dict] | None:
    """The states and progress stored at ``path``, or None if there is no file.

    ``like``: a states pytree of the expected structure (shapes and dtypes are checked against it).
    Raises ``CheckpointError`` for other settings, another layout version or a corrupt file.
    """
    if not os.path.exists(path):
        return None
    if not os.path.isfile(path):
        raise CheckpointError(f"checkpoint {os.fspath(path)!r} is not a file")
    leaves_like, treedef = jax.tree.flatten(like)
    try:
        with np.load(path, allow_pickle=False) as z:
            header = json.loads(bytes(z["header"]).decode())
            if not isinstance(header, dict) or header.get("format") != FORMAT:
                raise _corrupt(path, "no jaxdsmc header")
            if header.get("layout") != LAYOUT:
                raise CheckpointError(
                    f"checkpoint {os.fspath(path)!r} has state layout version {header.get('layout')}, this jaxdsmc "
                    f"reads version {LAYOUT}: remove it to start afresh"
                )
            if header.get("settings_hash") != _hash(settings):
                old = header.get("settings", {})
                diff = sorted(k for k in set(old) | set(settings) if old.get(k) != settings.get(k))
                raise CheckpointError(
                    f"checkpoint {os.fspath(path)!r} was made with other settings ({', '.join(diff) or 'hash'} "
                    "differ): use the same settings, another path, or remove it"
                )
            if header.get("tree") != str(treedef) or len(header.get("leaves", [])) != len(leaves_like):
                raise _corrupt(path, "the stored state has another structure")
            leaves = []
            for i, ref in enumerate(leaves_like):
                x = z[f"leaf{i}"]
                if x.shape != np.shape(ref) or x.dtype != np.dtype(ref.dtype):
                    raise _corrupt(path, f"leaf {i} has shape {x.shape} and dtype {x.dtype}")
                leaves.append(x)
            progress = header["progress"]
    except CheckpointError:
        raise
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile, UnicodeDecodeError) as exc:
        raise _corrupt(path, f"{type(exc).__name__}: {exc}") from None
    return jax.tree.unflatten(treedef, leaves), progress
