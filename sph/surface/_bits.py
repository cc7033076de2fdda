"""Bit intrinsics for the packed sign masks (LLVM ``ctpop`` / ``cttz`` on uint64).

The 3D marching-cubes path stores the node signs ``f >= iso`` of each x-row (axis 2, the
contiguous one) as 64-bit words; per-cell and per-edge work then happens 64 cells at a time with
bitwise operations, and only the set bits (active cells, crossing edges) are visited one by one.
"""
from llvmlite import ir
from numba import types
from numba.extending import intrinsic


@intrinsic
def popc(typingctx, x):
    """Number of set bits of a uint64 (returns uint64)."""
    if x != types.uint64:
        return None

    def codegen(context, builder, sig, args):
        return builder.ctpop(args[0])
    return types.uint64(types.uint64), codegen


@intrinsic
def ctz(typingctx, x):
    """Index of the lowest set bit of a non-zero uint64 (returns uint64)."""
    if x != types.uint64:
        return None

    def codegen(context, builder, sig, args):
        return builder.cttz(args[0], ir.Constant(ir.IntType(1), 1))
    return types.uint64(types.uint64), codegen
