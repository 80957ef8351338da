"""Writing a section's outputs: its statistics (``results/<mode>/<section>.json``) and figures.

Folders come from ``run.paths.folders``; JSON values from ``run.store.to_jsonable``.  A
result of one of the paper's bodies (``body.PAPER_BODIES``) goes to the mode's folders,
a result of any other body to that body's own (``output_of``).
"""
from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import re
import subprocess
from pathlib import Path

from ..body import PAPER_BODIES, Body, body_from_params, read_bodies
from .paths import folders, project_root
from .store import atomic_write_text, to_jsonable

__all__ = ["save_results", "load_results", "savefig", "provenance", "versions", "lock_state",
           "lock_pins", "LIBRARIES", "LOCK_FILE", "recorded_body", "bodies", "as_body",
           "is_paper_body", "output_of", "BODIES_FILE"]

#: The bodies file of the project (relative to its root).
BODIES_FILE = "reference/bodies.yaml"


def bodies(root=None) -> dict:
    """The project's bodies (``body.read_bodies`` of ``reference/bodies.yaml``), by key;
    empty where the root has no bodies file (the library used outside the project)."""
    root = Path(root) if root is not None else project_root()
    f = root / BODIES_FILE
    return read_bodies(f.read_text()) if f.exists() else {}


def as_body(body):
    """A ``Body`` from a Body, a ``Body.as_dict`` record, a section's parameters (dict
    with ``period_days``) or an object with a ``body()`` method (``captures.Params``)."""
    if isinstance(body, Body):
        return body
    if hasattr(body, "body") and callable(body.body):
        return body.body()
    if isinstance(body, dict) and "period_days" in body:
        return body_from_params(body, moments="moments" in body and "sigma" not in body)
    if isinstance(body, dict) and "period" in body:
        return Body.from_dict(body)
    raise ValueError(f"body must be a Body, a body record or a section's parameters, "
                     f"got {type(body).__name__}")


def is_paper_body(body) -> bool:
    """Whether ``body`` (anything ``as_body`` takes) is one of the paper's bodies
    (``body.PAPER_BODIES``), by the parameters that change a result (``Body.key``: not
    its name or a)."""
    key = as_body(body).key()
    return any(b.key() == key for b in PAPER_BODIES)


def output_of(body, root=None):
    """The output folder of a body's results: None for the paper's bodies (the mode's
    folders); the key of ``reference/bodies.yaml`` of an entry with the same parameters
    and name; else the body's name in lower case, runs of other characters as '-'."""
    b = as_body(body)
    if is_paper_body(b):
        return None
    for k, v in bodies(root).items():
        if v["body"].key() == b.key() and v["body"].name == b.name:
            return k
    slug = re.sub(r"[^a-z0-9]+", "-", b.name.lower()).strip("-")
    if not slug:
        raise ValueError(f"the body's name {b.name!r} makes no folder name")
    return slug


def _git_commit(root):
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root,
                              capture_output=True, text=True, timeout=10).stdout.strip() or None
    except Exception:
        return None


def _cpu_model():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or None


#: The libraries whose versions every result records (``provenance``): the ones whose
#: arithmetic its numbers pass through.  heyoka.py is added when the process imported it.
LIBRARIES = ("numpy", "scipy", "numba", "llvmlite")

#: The lock file ``make figures`` installs from (``requirements/``, ``make lock``).
LOCK_FILE = "requirements/figures.txt"


def lock_pins(path) -> dict:
    """``{name: version}`` of a lock file's pins that apply to this Python and platform
    (their environment markers evaluated here; names normalised as PEP 503 does)."""
    from packaging.requirements import Requirement
    from packaging.utils import canonicalize_name
    pins = {}
    for line in Path(path).read_text().splitlines():
        line = line.strip().rstrip("\\").strip()
        if not line or line.startswith(("#", "--", "-")):
            continue
        req = Requirement(line)
        if req.marker is not None and not req.marker.evaluate():
            continue
        spec = next(iter(req.specifier), None)
        if spec is not None and spec.operator == "==":
            pins[canonicalize_name(req.name)] = spec.version
    return pins


def versions() -> dict:
    """Versions of Python, of ``LIBRARIES`` and (when imported) of heyoka.py."""
    import sys
    from importlib.metadata import PackageNotFoundError, version
    out = {"python": platform.python_version()}
    names = LIBRARIES + (("heyoka",) if "heyoka" in sys.modules else ())
    for name in names:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def lock_state(root=None) -> dict:
    """The lock ``make figures`` installs from: its SHA-256 (first 16 hex digits) and
    whether the installed versions of ``LIBRARIES`` are the ones it pins for this
    Python (False after ``UNLOCKED=1``; None without a lock file)."""
    import hashlib
    from packaging.utils import canonicalize_name
    root = Path(root) if root is not None else project_root()
    f = root / LOCK_FILE
    if not f.exists():
        return {"lock": None, "lock_sha256": None, "matches_lock": None}
    pins = lock_pins(f)
    have = versions()
    match = all(pins.get(canonicalize_name(k)) == have[k] for k in LIBRARIES)
    return {"lock": LOCK_FILE, "lock_sha256": hashlib.sha256(f.read_bytes()).hexdigest()[:16],
            "matches_lock": match}


def provenance(root=None) -> dict:
    """Where and with what a result was computed: Python and library versions, the lock,
    machine architecture, CPU model, cores."""
    return {**versions(), **lock_state(root), "machine": platform.machine(),
            "cpu": _cpu_model(), "cores": os.cpu_count()}


def save_results(section, mode, stats, parameters=None, root=None) -> Path:
    """Write ``results/<mode>/<section>.json`` atomically (of another body than the
    paper's: ``results/<output>/<mode>/<section>.json``, ``output_of`` its body).

    Parameters
    ----------
    section : str
        Notebook/section name (``switching``, ``captures``, ...).
    mode : {"paper", "ci"}
    stats : dict
        Every statistic the section computes (plain values, lists, numpy values); its
        ``body`` (``Body.as_dict``) chooses the folder.
    parameters : dict, optional
        The notebook's parameters, recorded beside the statistics.
    """
    from .. import __version__
    root = Path(root) if root is not None else project_root()
    output = None if stats.get("body") is None else output_of(stats["body"], root)
    out = folders(mode, root, output)["results"] / f"{section}.json"
    doc = {"section": section, "mode": mode, **to_jsonable(stats),
           "_meta": {"hy51lib": __version__, "commit": _git_commit(root),
                     "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                     **provenance(root),
                     "parameters": to_jsonable(parameters or {})}}
    atomic_write_text(out, json.dumps(doc, indent=2, sort_keys=False) + "\n")
    return out


def recorded_body(doc):
    """The body a results document records (``Body.as_dict``), or None for a document
    written before results recorded their body (then every section was of 2006 HY51)."""
    return doc.get("body") if isinstance(doc, dict) else None


def load_results(section, mode="paper", root=None, output=None):
    """The stored statistics of a section, or None (``output``: the folder of another
    body's results, ``output_of``; None: the paper's)."""
    root = Path(root) if root is not None else project_root()
    f = folders(mode, root, output)["results"] / f"{section}.json"
    if not f.exists():
        return None
    return json.loads(f.read_text())


def savefig(fig, section, name, mode, root=None, body=None):
    """Save a figure as ``<section>-<name>.pdf`` and ``.png`` in the mode's figure folder
    (of ``body``'s output folder when it is not one of the paper's: anything ``as_body``
    takes, e.g. the section's parameters), each written to a temporary file of this
    process and renamed into place (a reader never sees half a figure)."""
    d = folders(mode, root, None if body is None else output_of(body, root))["figures"]
    stem = d / f"{section}-{name}"
    for suffix, kw in ((".pdf", {"metadata": {"CreationDate": None}}), (".png", {"dpi": 150})):
        # no creation date in the PDF: an unchanged figure gives an unchanged file
        final = stem.with_suffix(suffix)
        tmp = d / f".{final.name}.{os.getpid()}.tmp"
        fig.savefig(tmp, format=suffix[1:], bbox_inches="tight", **kw)
        os.replace(tmp, final)
    return stem.with_suffix(".png")
