"""Coefficients on huge pages (hy51lib._memory): same values, 2 MiB aligned, same walks."""
import copy
import mmap

import numpy as np
import pytest

from hy51lib import HY51, fastmap
from hy51lib._memory import HUGE_PAGE, on_huge_pages
from hy51lib.maps.bspline import Table
from hy51lib.maps.grid import Band, GridSpec

THP = hasattr(mmap, "MADV_HUGEPAGE")


@pytest.mark.parametrize("dtype", [np.float64, np.int64, np.float32])
def test_copy_keeps_values_shape_dtype_and_is_independent(dtype):
    a = np.arange(3 * (HUGE_PAGE // 8 + 5), dtype=dtype).reshape(3, -1)[:, ::-1]
    b = on_huge_pages(a)
    assert b.dtype == a.dtype and b.shape == a.shape and b.flags.c_contiguous
    assert b.flags.writeable and np.array_equal(a, b)
    b[0, 0] = -1
    assert a[0, 0] != -1                                # a copy, not a view
    if THP:
        assert b.ctypes.data % HUGE_PAGE == 0


def test_small_arrays_are_ordinary_copies():
    a = np.linspace(0.0, 1.0, 100)
    b = on_huge_pages(a)
    assert np.array_equal(a, b) and b.base is None     # owns ordinary heap memory
    assert on_huge_pages(a, min_bytes=0).base is not None or not THP


def test_table_on_huge_pages_walks_bit_for_bit_as_on_ordinary_memory():
    """A 5.6 MB table: its coefficients start on a 2 MiB boundary, and 16 chaotic walks
    of 2e4 orbits end at the very same states as on an ordinary copy of them."""
    spec = GridSpec((Band(0.0, 1000.0, 0.1, 32),))
    t = Table.from_function(spec, lambda W, P: (2.5 * np.sin(2 * P + 0.01 * W)
                                                - 0.001 * (W - 500.0), 0.3 * np.cos(2 * P)), body=HY51)
    assert t.packed.nbytes > 2 * HUGE_PAGE
    if THP:
        assert t.packed.ctypes.data % HUGE_PAGE == 0
    plain = copy.copy(t)
    plain.packed = np.array(t.packed)
    assert plain.packed.ctypes.data != t.packed.ctypes.data
    rng = np.random.default_rng(3)
    th0, w0 = rng.uniform(0, np.pi, 16), rng.uniform(100.0, 900.0, 16)
    det = fastmap.CaptureDetector(quiet_orbits=10**9)
    a = fastmap.walk_many(t, th0, w0, 20_000, det, lanes=8)
    b = fastmap.walk_many(plain, th0, w0, 20_000, det, lanes=8)
    assert [(r.theta, r.omega, r.n_orbits) for r in a] == [(r.theta, r.omega, r.n_orbits)
                                                          for r in b]
    assert np.ptp([r.omega for r in a]) > 10.0          # the walks went somewhere
    assert t.body == HY51
