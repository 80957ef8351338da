"""On-disk caching: stable hashes of inputs, atomic writes, memoised computations.

The orchestration layer (tables, ensembles, notebooks) owns caching; kernels never
touch the disk.  Every cache file is named by a hash of *every* input that changes
its content, and is written to a temporary file in the same folder, fsynced and
renamed, so a killed run never leaves a half-written file under the final name.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from .paths import relative

__all__ = ["stable_hash", "canonical_json", "atomic_write_bytes", "atomic_write_text",
           "save_npz", "load_npz", "memo", "to_jsonable"]


def _canon(obj):
    if isinstance(obj, dict):
        return {str(k): _canon(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, (list, tuple)):
        return [_canon(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return {"__ndarray__": hashlib.sha256(np.ascontiguousarray(obj).tobytes()).hexdigest(),
                "dtype": str(obj.dtype), "shape": list(obj.shape)}
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return repr(v) if not math.isfinite(v) else float.hex(v)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if hasattr(obj, "key") and callable(obj.key):
        return _canon(obj.key())
    return obj


def canonical_json(obj) -> str:
    """A deterministic JSON text of ``obj`` (floats exact, arrays by content hash)."""
    return json.dumps(_canon(obj), sort_keys=True, separators=(",", ":"))


def stable_hash(obj, length=16) -> str:
    """Hex digest identifying ``obj`` (dicts, lists, numbers, arrays, Body) across runs."""
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:length]


def atomic_write_bytes(path, data: bytes):
    """Write ``data`` to ``path`` atomically (temporary file, fsync, rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_text(path, text: str):
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def save_npz(path, **arrays):
    """Save arrays to an ``.npz`` atomically, with a SHA-256 checksum of the payload."""
    import io
    payload = {k: np.asarray(v) for k, v in arrays.items()}
    digest = hashlib.sha256()
    for k in sorted(payload):
        digest.update(k.encode())
        digest.update(np.ascontiguousarray(payload[k]).tobytes())
    buf = io.BytesIO()
    np.savez(buf, __checksum__=np.array(digest.hexdigest()), **payload)
    atomic_write_bytes(path, buf.getvalue())


def load_npz(path):
    """Load an ``.npz`` written by ``save_npz``; raise ``ValueError`` if the checksum fails."""
    with np.load(path, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    stored = str(data.pop("__checksum__", ""))
    digest = hashlib.sha256()
    for k in sorted(data):
        digest.update(k.encode())
        digest.update(np.ascontiguousarray(data[k]).tobytes())
    if stored != digest.hexdigest():
        raise ValueError(f"checksum mismatch in {path}")
    return data


def memo(directory, name, key, compute, *, verbose=True):
    """Return ``compute()`` (a dict of arrays), cached on disk under a hash of ``key``.

    Parameters
    ----------
    directory : path
        Cache folder.
    name : str
        A readable prefix of the file name.
    key : dict
        Every input that changes the result (parameters, body, tolerances, versions).
    compute : callable
        ``compute() -> dict[str, array_like]``.

    Returns
    -------
    dict of ndarray
    """
    path = Path(directory) / f"{name}-{stable_hash(key)}.npz"
    if path.exists():
        try:
            data = load_npz(path)
            if verbose:
                print(f"[cache] loaded {relative(path)}")
            return data
        except Exception as exc:  # corrupt or truncated: recompute
            import warnings
            warnings.warn(f"cache file {path} unreadable ({exc}); recomputing")
    data = {k: np.asarray(v) for k, v in compute().items()}
    save_npz(path, **data)
    atomic_write_text(path.with_suffix(".key.json"), json.dumps(_canon(key), indent=1))
    return data


def to_jsonable(obj):
    """Convert numpy scalars/arrays and non-finite floats into plain JSON values."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj
