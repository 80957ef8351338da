"""Compiled closures that numba's on-disk cache finds again in the next process.

numba keys the cached machine code of a closure by the pickled contents of its cells.
A kernel built by a factory over other kernels (``walker.make_walker(step)``,
``dop853.make_dop853(rhs)``, ``tangent.make_gali2(step)``) closes over dispatchers,
and a dispatcher pickles with a uuid drawn at random in every process (and with its
function by value, globals and all), so such a kernel was compiled again in every
process: 6 s for the B-spline walker, 30 s and more for the solvers' walkers.
``njit_closure`` keys those cells by what they name instead: a dispatcher by its module
and qualified name (and, for a closure itself, its own cells), any other value by its
repr.  Which code a name stands for is covered by the cache folder, keyed by the code
of every kernel (``hy51lib._configure_numba_cache``): an edited kernel gets a new
folder.
"""
import hashlib

from numba import njit
from numba.core.caching import FunctionCache

__all__ = ["njit_closure", "describe"]


def describe(value):
    """A text that names a closure cell's value the same way in every process."""
    py_func = getattr(value, "py_func", None)
    if py_func is not None:                   # a dispatcher: its function, and its cells
        cells = tuple(describe(c.cell_contents) for c in py_func.__closure__ or ())
        return f"{py_func.__module__}.{py_func.__qualname__}{cells if cells else ''}"
    if isinstance(value, (bool, int, float, str, type(None))):
        return repr(value)
    if isinstance(value, tuple):
        return "(" + ", ".join(describe(v) for v in value) + ")"
    raise TypeError(f"a compiled closure may only close over kernels and plain values, "
                    f"not {type(value).__name__}")


class _ClosureCache(FunctionCache):
    """numba's function cache with the cells keyed by ``describe``, not by pickles."""

    def _index_key(self, sig, codegen):
        cells = tuple(describe(c.cell_contents) for c in self._py_func.__closure__ or ())
        digest = lambda b: hashlib.sha256(b).hexdigest()  # noqa: E731
        return (sig, codegen.magic_tuple(),
                (digest(self._py_func.__code__.co_code), digest(repr(cells).encode())))


def njit_closure(fn, name=None, **options):
    """``numba.njit(cache=True, nogil=True, **options)(fn)`` for a closure ``fn``, with the
    cache keyed by ``describe`` of its cells; ``name`` renames it first (numba files a
    closure's cache under its name: one name per kernel built)."""
    if name is not None:
        fn.__qualname__ = fn.__name__ = name
    disp = njit(nogil=True, **options)(fn)
    disp._cache = _ClosureCache(disp.py_func)
    return disp
