"""Where the fast maps' coefficient arrays live: on transparent huge pages, where Linux offers them.

A walk in the chaotic zone lands in a new cell of a table of 8–25 MB every orbit.  With
4 KiB pages each such look-up also misses the TLB (a few MB of reach), and the page walk
delays the prefetch that the walkers issue one interleaved step ahead; 2 MiB pages cover
the whole table with a few TLB entries.  Only where the array lives changes, never its
values, so walks are bit for bit those on ordinary memory (``tests/test_memory.py``).
The gain is measured by ``benchmarks/bench_fastmap.py`` (row ``huge_pages``, ordinary
memory against huge pages for the same table in the same run).
"""
from __future__ import annotations

import mmap

import numpy as np

__all__ = ["HUGE_PAGE", "on_huge_pages"]


#: Size and alignment of a transparent huge page on x86-64 and arm64 Linux, bytes.
HUGE_PAGE = 1 << 21


def on_huge_pages(a, min_bytes=HUGE_PAGE):
    """A C-contiguous copy of ``a`` in anonymous memory advised for huge pages.

    Parameters
    ----------
    a : array_like
        The array (any dtype and shape).
    min_bytes : int
        Arrays smaller than this are returned as an ordinary contiguous copy (a huge
        page would not pay for itself).

    Returns
    -------
    ndarray
        Same dtype, shape and values as ``a``, writeable, starting on a 2 MiB boundary
        of a mapping advised with ``MADV_HUGEPAGE`` (the kernel backs it with huge pages
        when ``/sys/kernel/mm/transparent_hugepage/enabled`` is ``always`` or
        ``madvise``).  Where the platform has no such advice (not Linux), or the array
        is small, an ordinary copy.  The mapping lives as long as the array (it is the
        array's base).
    """
    a = np.asarray(a)
    if a.nbytes < min_bytes or not hasattr(mmap, "MADV_HUGEPAGE"):
        return np.array(a, order="C", copy=True)
    size = (a.nbytes + 2 * HUGE_PAGE - 1) // HUGE_PAGE * HUGE_PAGE
    mm = mmap.mmap(-1, size, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    try:
        mm.madvise(mmap.MADV_HUGEPAGE)
    except OSError:                   # THP compiled out: ordinary pages, still correct
        pass
    raw = np.frombuffer(mm, dtype=np.uint8)
    start = (-raw.ctypes.data) % HUGE_PAGE
    out = raw[start:start + a.nbytes].view(a.dtype).reshape(a.shape)
    out[...] = a
    return out
