"""The squared distances from a query to the centres of one bucket of a cell list, in SIMD lanes.

A bucket of :mod:`gbds.learning._llm_grid` stores its :data:`~gbds.learning._llm_grid.BUCKET` centres axis
by axis, so axis j of all its entries is one contiguous run. The distances are then BUCKET independent
sums, one per entry, that could run side by side; but numba leaves LLVM's SLP vectorizer off (it
miscompiled, numba PR 8852), and with it off the loop over the entries runs one lane at a time, at a few
times the cost (docs/performance.md). :func:`_bucket_lanes` therefore writes the
vector instructions itself: per axis one broadcast of x_j and, per four entries, a load, a subtraction, a
multiplication and an addition. Each lane adds its squares in axis order starting from 0, with no fused
multiply-add (no fastmath, as everywhere in gbds): the bits of the scalar sum in
:func:`gbds.learning._llm_grid._dist2`.
"""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from gbds._numba import helper
from gbds._typing import FloatArray
from gbds.learning._llm_grid import BUCKET, Padded

#: Doubles per SIMD register (AVX2); BUCKET is a multiple of it.
_WIDTH = 4

#: The BUCKET squared distances of one bucket, in entry order.
Lanes = tuple[float, ...]


@intrinsic
def _bucket_lanes(typingctx: Any, slots: Any, b: Any, xs: Any) -> Any:
    """Typing and code of ``_bucket_lanes(slots, b, xs)``: |x - c_t|^2 for the BUCKET entries t of bucket b
    (row b of the C-contiguous float64 array ``slots``), x the padded query ``xs`` (A floats)."""
    if not (
        isinstance(slots, types.Array)
        and slots.ndim == 2
        and slots.layout == "C"
        and slots.dtype == types.float64
        and isinstance(b, types.Integer)
        and isinstance(xs, types.UniTuple)
        and xs.dtype == types.float64
    ):
        return None
    a = xs.count
    lanes = types.UniTuple(types.float64, BUCKET)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        rows, bucket, query = args
        array = context.make_array(signature.args[0])(context, builder, rows)
        start = cgutils.get_item_pointer(
            context, builder, signature.args[0], array, [bucket, context.get_constant(types.intp, 0)]
        )
        vector = ir.VectorType(ir.DoubleType(), _WIDTH)
        i32 = ir.IntType(32)
        blank = ir.Constant(vector, ir.Undefined)
        spread = ir.Constant(ir.VectorType(i32, _WIDTH), [0] * _WIDTH)
        sums = [ir.Constant(vector, [0.0] * _WIDTH) for _ in range(BUCKET // _WIDTH)]
        for j in range(a):
            xj = builder.shuffle_vector(
                builder.insert_element(blank, builder.extract_value(query, j), ir.Constant(i32, 0)),
                blank,
                spread,
            )
            for h in range(BUCKET // _WIDTH):
                at = builder.gep(start, [ir.Constant(ir.IntType(64), j * BUCKET + h * _WIDTH)])
                d = builder.fsub(xj, builder.load(builder.bitcast(at, vector.as_pointer()), align=8))
                sums[h] = builder.fadd(sums[h], builder.fmul(d, d))
        out = cgutils.get_null_value(context.get_value_type(lanes))
        for h in range(BUCKET // _WIDTH):
            for t in range(_WIDTH):
                lane = builder.extract_element(sums[h], ir.Constant(i32, t))
                out = builder.insert_value(out, lane, h * _WIDTH + t)
        return out

    return lanes(slots, b, xs), codegen


@helper
def _bucket_dist2(slots: FloatArray, b: int, xs: Padded) -> tuple[Lanes, float]:
    """(|x - c_t|^2 for every entry t of bucket b, the smallest of them); unused entries give +inf, so a
    bucket with nothing near is skipped whole."""
    d2: Lanes = _bucket_lanes(slots, b, xs)  # type: ignore[call-arg]  # numba supplies typingctx
    low = d2[0]
    for t in range(1, BUCKET):
        low = min(low, d2[t])
    return d2, low
