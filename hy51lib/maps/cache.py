"""The one load-or-build protocol of the maps' tables (any kind that integrates samples).

A table is a file ``<folder>/<prefix>-<hash of its key>.npz`` (``run.store.save_npz``:
written atomically, with a checksum verified on load).  ``load_or_build`` returns it
from there when the key stored inside equals the requested one; otherwise (missing,
corrupt, truncated or foreign: with a warning) it builds it with checkpoints in
``<folder>/partial-<stem>/`` (an interrupted build resumes there), writes it and
removes the checkpoints.  ``process_cached`` is how a table travels to worker
processes: as its path, read once per process.
"""
from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path

from ..run.paths import relative
from ..run.store import stable_hash

__all__ = ["table_file", "load_or_build", "process_cached", "same_key"]

_PROCESS = {}


def table_file(folder, prefix, key) -> Path:
    """``<folder>/<prefix>-<stable_hash(key)>.npz``."""
    return Path(folder) / f"{prefix}-{stable_hash(key)}.npz"


def same_key(stored, key) -> bool:
    """Whether a key read back from a file's JSON metadata is ``key``."""
    return stored == json.loads(json.dumps(key))


def load_or_build(path, key, read, build, write, what="table", describe="", verbose=True):
    """The object stored at ``path`` under ``key``, else built, written there and returned.

    Parameters
    ----------
    path : Path
        The file (``table_file``).
    key : dict
        What identifies the content; ``read`` returns the key stored in the file.
    read : callable
        ``read(path) -> (obj, stored_key)``; may raise on a bad file.
    build : callable
        ``build(checkpoint_dir) -> obj``.
    write : callable
        ``write(obj, path)`` (atomic, ``run.store.save_npz``).
    what, describe : str
        Label of the messages; what is built (e.g. "507776 orbits").

    Returns
    -------
    The object, with ``obj.path = path``.
    """
    path = Path(path)
    if path.exists():
        try:
            obj, stored = read(path)
            if not same_key(stored, key):
                raise ValueError("stored key differs from the requested one")
            if verbose:
                print(f"[{what}] loaded {relative(path)}")
            obj.path = path
            return obj
        except Exception as exc:  # corrupt, truncated or foreign: rebuild
            warnings.warn(f"{what} cache {path} unusable ({exc}); rebuilding")
            path.unlink(missing_ok=True)
    ck = path.parent / f"partial-{path.stem}"
    if verbose:
        print(f"[{what}] building {describe} -> {relative(path)}".replace("  ", " "))
    obj = build(ck)
    write(obj, path)
    shutil.rmtree(ck, ignore_errors=True)
    obj.path = path
    return obj


def process_cached(path, read):
    """``read(path)[0]``, once per process (how a cached table reaches a worker)."""
    obj = _PROCESS.get(str(path))
    if obj is None:
        obj, _ = read(Path(path))
        obj.path = Path(path)
        _PROCESS[str(path)] = obj
    return obj
