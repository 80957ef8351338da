"""hy51lib: spin-orbit resonances of high-eccentricity asteroids.

Reference companion to Makarov, Goldin & Veras, "Spin-orbit resonances of
high-eccentricity asteroids: regular, switching, and jumping".

Kernels (numba, pure functions of floats and arrays): ``kepler``, ``integrate``,
``planar``.  Orchestration (parameters, classification, reports): ``body``,
``classify``, ``report``.
"""
import hashlib as _hashlib
import os as _os
from pathlib import Path as _Path


def _configure_numba_cache():
    """Key numba's on-disk cache by a hash of every source file of the package.

    Numba invalidates a cached kernel only when *its own* file changes; a kernel that
    calls a jitted function of another module (planar -> taylor, gali -> planar, ...)
    would otherwise keep the callee's old machine code after an edit.  A cache folder
    named by the hash of all sources (and numba's version) makes any change a clean
    recompile.  An explicit ``NUMBA_CACHE_DIR`` is respected.
    """
    import numba

    if _os.environ.get("NUMBA_CACHE_DIR"):
        return
    h = _hashlib.sha256(numba.__version__.encode())
    for f in sorted(_Path(__file__).parent.glob("*.py")):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    base = _Path(_os.environ.get("HY51_CACHE_HOME")
                 or _Path(_os.environ.get("XDG_CACHE_HOME") or _Path.home() / ".cache") / "hy51lib")
    numba.config.CACHE_DIR = str(base / "numba" / h.hexdigest()[:16])


_configure_numba_cache()

from .body import HY51, HY51_3D, Body, moments_from_ratios  # noqa: E402

__version__ = "0.1.0"
__all__ = ["Body", "HY51", "HY51_3D", "moments_from_ratios", "__version__"]
