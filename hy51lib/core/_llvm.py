"""LLVM intrinsics that numba does not expose (for the kernels' hot loops).

Only ``prefetch`` so far: the fast map's walks jump across an 8 MB table every orbit
in the chaotic zone, so each orbit would wait ~100 cycles for its coefficients
(an L2 miss); asking for them one interleaved step ahead hides that wait.  A
prefetch is a hint: it never changes a result, only when memory arrives.
"""
from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["prefetch"]


@intrinsic
def prefetch(typingctx, arr, idx):
    """Hint the CPU to bring ``arr[idx]`` into all cache levels (``llvm.prefetch``,
    read, high temporal locality).  ``idx`` is not checked: an address outside the
    array is harmless (prefetches do not fault) but useless."""
    if not isinstance(arr, types.Array) or not isinstance(idx, types.Integer):
        return None
    sig = types.void(arr, idx)

    def codegen(context, builder, signature, args):
        aryty, _ = signature.args
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]],
                                       wraparound=False, boundscheck=False)
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
        fn = builder.module.declare_intrinsic("llvm.prefetch", [i8p], fnty)
        # (address, rw = 0 read, locality = 3 keep in all levels, cache type = 1 data)
        builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)])
        return context.get_dummy_value()

    return sig, codegen
