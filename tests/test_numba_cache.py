"""numba's cache folder is keyed by the kernels' code, not their prose."""
import hy51lib


def _digest(tmp_path, text):
    f = tmp_path / "k.py"
    f.write_text(text)
    return hy51lib._code_digest(f)


def test_prose_does_not_change_the_key_code_does(tmp_path):
    base = '"""Module."""\n\ndef f(x):\n    """Doc."""\n    return x + 1  # note\n'
    prose = ('"""Module, reworded at length."""\n\n\ndef f(x):\n    """Another doc,\n'
             '    two lines."""\n    # a comment\n    return x + 1\n')
    code = '"""Module."""\n\ndef f(x):\n    """Doc."""\n    return x + 2  # note\n'
    assert _digest(tmp_path, base) == _digest(tmp_path, prose)
    assert _digest(tmp_path, base) != _digest(tmp_path, code)
    # a string that is code (not the first statement) is not a docstring
    assert _digest(tmp_path, 'def f():\n    x = 1\n    "s"\n    return x\n') != \
        _digest(tmp_path, 'def f():\n    x = 1\n    "t"\n    return x\n')


# --------------------------------------------------------------------------- closures

_PROBE = """
import math, sys
import numpy as np
from hy51lib import HY51, fastmap, planar
from hy51lib.core import bspline, planar as cp
from hy51lib.maps.bspline import Table
from hy51lib.maps.grid import Band, GridSpec
t = Table.from_function(GridSpec((Band(0.0, 20.0, 1.0, 8),)),
                        lambda W, P: (0.1 * np.sin(2 * P) + 0 * W, 0 * W), HY51)
fastmap.walk_many(t, [0.1], [10.0], 5)
planar.aphelion_section(math.pi, 10.0, 1, HY51, method="dop853")
print(len(bspline.bspline_walk.stats.cache_misses), len(cp._dop853_planar.stats.cache_misses))
"""


def test_kernels_built_by_factories_are_found_in_the_cache(tmp_path):
    """A walker (``make_walker(step)``) and a DOP853 kernel (``make_dop853(rhs)``) close
    over other kernels: compiled in one process, the next one loads them from the cache
    (``core._closures``), where numba's own key, a pickle holding a uuid drawn at random,
    would compile them again in every process."""
    import os
    import subprocess
    import sys
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    runs = [subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                           text=True, timeout=600) for _ in range(2)]
    assert all(r.returncode == 0 for r in runs), runs[-1].stderr[-2000:]
    assert runs[0].stdout.split() == ["1", "1"]          # compiled once each
    assert runs[1].stdout.split() == ["0", "0"]          # compiled never: loaded


def test_a_closure_over_an_unnamed_value_is_refused():
    import numpy as np
    import pytest
    from hy51lib.core._closures import describe
    assert describe((True, 3, "x")) == "(True, 3, 'x')"
    with pytest.raises(TypeError, match="ndarray"):
        describe(np.zeros(3))
