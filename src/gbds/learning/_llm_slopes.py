"""The local linear map's slope kernel: dg/dx at many points, the blend of the prototypes' W_p / d.

With psi_p = b_p / sum_q b_q over the prototypes within the cutoff, g(x) = sum_p psi_p L_p(x) with
L_p(x) = W_p (x - c_p) / d + o_p, so

    dg/dx = sum_p psi_p W_p / d + sum_p L_p(x) (d psi_p / dx)^T.

The kernel returns the first term only: the second is sum_p psi_p (L_p(x) - g(x)) ((c_p - x) - (c_bar - x))^T
/ d^2 (c_bar the psi-weighted mean centre), the neighbours' disagreement at x weighted by how far their
centres lie from the mean, which is small where the prototypes' linear models agree (a smooth, well trained
map) and is exactly the part that makes g rough. When no prototype lies within the cutoff, g is the nearest
prototype's linear model and its slope W_p / d is exact.
"""

from __future__ import annotations

import numpy as np

from gbds._hashgrid import EMPTY as _EMPTY
from gbds._hashgrid import cell_of as _cell_of
from gbds._numba import entry
from gbds._typing import FloatArray, IntArray
from gbds.learning._llm_grid import _AXES, _CELL_MARGIN, _GRID_LIMIT
from gbds.learning._llm_search import _BUFFER, _gather, _nearest


@entry
def _slopes_batch_kernel(
    X: FloatArray,
    out: FloatArray,
    F: FloatArray,
    nxt: IntArray,
    table: IntArray,
    cells: int,
    d: float,
    cutoff: float,
) -> None:
    """out[r] = sum_p psi_p W_p / d at X[r] (N, n, k), with at least one prototype (in ``cells`` cells).

    psi_p = b_p / sum b over the prototypes within the cutoff of X[r]; the nearest prototype's W_p / d
    when none is. ``out`` must hold zeros on entry.
    """
    k = table.shape[1] - 1
    n = out.shape[1]
    cut = cutoff * d
    cell = cut * _CELL_MARGIN
    inv_d = 1.0 / d
    cell_x = np.empty(k, dtype=np.int64)
    key = np.empty(k, dtype=np.int64)
    idx = np.empty(_BUFFER, dtype=np.int64)
    bw = np.empty(_BUFFER, dtype=np.float64)
    for r in range(X.shape[0]):
        x = X[r]
        in_grid = _cell_of(x, cell, _GRID_LIMIT, cell_x)
        count = 0
        s = 0.0
        far_p = _EMPTY
        far_d2 = np.inf
        if in_grid:
            count, s, idx, bw, far_p, far_d2, _ = _gather(
                x, F, nxt, table, cell_x, key, cell, cut * cut, 0.5 / (d * d), idx, bw
            )
        if count == 0:
            idx[0] = _nearest(x, F, nxt, table, cells, cut, in_grid, cell_x, far_p, far_d2)
            bw[0] = 1.0
            s = 1.0
            count = 1
        for m in range(count):
            p = idx[m]
            f = bw[m] / s * inv_d
            for i in range(n):
                row = _AXES + n + _AXES * i
                for j in range(k):
                    out[r, i, j] += f * F[p, row + j]
