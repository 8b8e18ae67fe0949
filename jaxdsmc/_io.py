"""Output files written whole or not at all, and strict JSON.

Every file the tool writes (results, tables, figures, checkpoints, benchmark outputs) goes through
``write_atomic`` or ``write_with``: the bytes go to a temporary file in the target's folder, are flushed and
fsynced, the temporary file is renamed over the target (``os.replace`` is atomic on POSIX) and the folder is
fsynced (the rename itself survives a crash), so an interrupted write leaves the old file or none, never a
partial one. A command prints its report only once its files are written: what it says is on disk.

JSON is strict (RFC 8259 has no NaN or Infinity): ``to_strict`` replaces every non-finite float by null
and records where, so that the caller can say why in its "warnings".
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable, Mapping

import numpy as np


def write_atomic(path: str | os.PathLike, data: bytes | str) -> None:
    """Write ``data`` to ``path`` atomically (temporary file, fsync, rename)."""
    raw = data.encode() if isinstance(data, str) else data

    def write(tmp: str) -> None:
        with open(tmp, "wb") as fh:
            fh.write(raw)

    write_with(path, write)


def write_with(path: str | os.PathLike, writer: Callable[[str], None]) -> None:
    """Atomic, durable write for libraries that want a file name (``writer(tmp_path)``, e.g. ``fig.savefig``).

    Parameters
    ----------
    path : str or PathLike
        The file to write; its folder must exist.
    writer : callable
        ``writer(tmp)`` writes the whole file to the path ``tmp`` (in the same folder).
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    base, ext = os.path.splitext(os.path.basename(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{base}.", suffix=f".tmp{ext}")
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.chmod(tmp, 0o666 & ~umask)  # the mode of a plain open(), not mkstemp's private 0600
        writer(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    _fsync_folder(folder)


def _fsync_folder(folder: str) -> None:
    """fsync a folder: its entry for a renamed file reaches the disk (else a crash can undo the rename)."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:  # a platform without folder descriptors (Windows)
        return
    try:
        os.fsync(fd)
    except OSError:  # a file system that cannot fsync a folder: the rename is all it offers
        pass
    finally:
        os.close(fd)


def to_strict(obj, path: str = "", nulled: list[str] | None = None):
    """``obj`` with NumPy scalars and arrays made plain and every non-finite float replaced by None.

    The JSON paths of the replaced values are appended to ``nulled`` (e.g. ``"temperature[3]"``).
    """
    if isinstance(obj, Mapping):  # dicts and the typed results (jaxdsmc.results)
        return {k: to_strict(v, f"{path}.{k}" if path else str(k), nulled) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_strict(v, f"{path}[{i}]", nulled) for i, v in enumerate(obj)]
    if isinstance(obj, np.ndarray):
        return to_strict(obj.tolist(), path, nulled)
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if math.isfinite(x):
            return x
        if nulled is not None:
            nulled.append(path)
        return None
    return obj


def dumps(obj, nulled: list[str] | None = None) -> str:
    """Strict JSON text of ``obj`` (see ``to_strict``)."""
    return json.dumps(to_strict(obj, nulled=nulled), indent=1, allow_nan=False) + "\n"


#: Version of the result files' layout: raised when a key changes meaning or goes (new keys keep it).
#: 2: the Green-Kubo headlines eta_star, kappa_star, mu_star are the direct integrals (Eq. 24), formerly
#: ``*_direct``; the exponential fits (Eq. 27), formerly the headlines, are ``*_fit`` (docs/validation.md).
SCHEMA_VERSION = 2


def stamped(result: Mapping) -> dict:
    """``result`` led by the versions that say how to read it: schema_version (``SCHEMA_VERSION``) and
    jaxdsmc_version (the package's)."""
    from jaxdsmc import __version__

    return {"schema_version": SCHEMA_VERSION, "jaxdsmc_version": __version__, **result}


def write_json(path: str | os.PathLike, obj, nulled: list[str] | None = None) -> None:
    """Write ``obj`` as strict JSON, atomically."""
    write_atomic(path, dumps(obj, nulled))
