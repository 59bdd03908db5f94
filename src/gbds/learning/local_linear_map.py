"""The inverse estimate g(x*) of Goal Babbling, learned online as a local linear map (LLM).

Rolf, Steil & Gienger's Online Goal Babbling needs a regressor from task vectors x [m] (k = 2 or 3 dims of
position, 1 works too, or up to 6: a pose with its orientation scaled to metres) to joint commands q (n
joints, [rad] or [m]) that starts as the home posture q_home and is trained one weighted sample at a time.
:class:`LocalLinearMap` is that regressor: it implements the loop's
:class:`~gbds.learning.model.InverseModel` interface and its allocation-free fast path
:class:`~gbds.learning.model.FastInverseModel` (``predict_into``, ``update_unchecked``). Its prototypes
c_p sit on a spatial hash grid (``_llm_grid``), searched (``_llm_search``, ``_llm_forest``), asked
(``_llm_predict``) and trained (``_llm_update``) by numba kernels.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._hashgrid import rehash as _rehash
from gbds._io import atomic_write_bytes, npz_bytes
from gbds._typing import FloatArray, IntArray
from gbds._validation import as_float, as_int, as_matrix, as_vector, positive_float, task_dimension
from gbds.exceptions import InvalidInput, ShapeError
from gbds.learning._llm_codes import _INSERTED_NEW_CELL, _check_x_out, _raise_for
from gbds.learning._llm_file import _read_model_file
from gbds.learning._llm_grid import (
    _CELL_MARGIN,
    MAX_TASK_DIM,
    MapArrays,
    Pad,
    axes_of,
    compacted_lists,
    grown_lists,
    pad_of,
)
from gbds.learning._llm_predict import _predict_batch_kernel, _predict_kernel
from gbds.learning._llm_state import _checked_rows, _checked_scalars, _indexed, _state_arrays
from gbds.learning._llm_update import _update_kernel

__all__ = [
    "DEFAULT_CUTOFF",
    "DEFAULT_POSE_CUTOFF",
    "DEFAULT_POSE_RADIUS",
    "DEFAULT_RADIUS",
    "LocalLinearMap",
]

PathLike = str | os.PathLike[str]

_F64 = np.dtype(np.float64)
#: The map as kernels take it (:meth:`LocalLinearMap.kernel_arrays`): (q_home (n,), its arrays
#: (``MapArrays``), [d, cutoff, eta], [k], its pad (``Pad``: A zeros, the rows' axes as a type)).
LlmArrays = tuple[FloatArray, MapArrays, FloatArray, IntArray, Pad]
#: The radius d [m] by default, for positions (k <= 3) and for task spaces with orientation (k > 3): a 6-D
#: task space holds many more prototypes per metre of position at one radius, and on panda's 81 poses d =
#: 0.05 m learns both position and angle faster than 0.03 m (docs/orientation.md).
DEFAULT_RADIUS, DEFAULT_POSE_RADIUS = 0.03, 0.05
#: The neighbour cutoff [d] by default, likewise: in 6-D 1.7 d learns poses about as well as 2 d with
#: 0.85^6 = 0.38 of the neighbours, so a pose sample costs far less (chosen by measurement in
#: docs/orientation.md).
DEFAULT_CUTOFF, DEFAULT_POSE_CUTOFF = 3.0, 1.7


def _writable_c(a: FloatArray) -> bool:
    flags = a.flags
    return bool(flags.writeable and flags.c_contiguous)


def _fast_vector(value: ArrayLike, size: int, name: str) -> FloatArray:
    """``value`` unchanged if the kernels can take it as is (they check length and finiteness)."""
    if type(value) is np.ndarray and value.dtype is _F64 and value.ndim == 1 and value.flags.c_contiguous:
        return value
    return np.ascontiguousarray(as_vector(value, size, name))


class LocalLinearMap:
    """Local linear map g(x*) of Online Goal Babbling (Rolf, Steil & Gienger).

    Prototypes c_p (k,) [m] each hold a linear model q ~ W_p (x - c_p) / d + o_p; W is in joint units per
    radius d, so that offsets and slopes learn at the same speed with one learning rate eta (for the plain
    gradient on a slope per metre a prototype would learn ~1/d^2 slower). The output is the blend

        g(x) = sum_p b_p (W_p (x - c_p) / d + o_p) / sum_p b_p,   b_p = exp(-|x - c_p|^2 / (2 d^2)),

    over the prototypes within ``cutoff * d`` of x. With none there, the nearest prototype's linear model is
    extrapolated alone (this is what makes targets far from everything seen fail, as in the paper); with no
    prototype at all, g(x) = q_home.

    :meth:`update` (x, q, w) first inserts a prototype at c = x if none lies within d of x, whatever the
    weight (the map's coverage follows the observed positions only): o = g(x) and W = the b-weighted mean of
    the neighbours' W (the nearest one's W if none is within the cutoff, zero for the first prototype), so
    g(x) does not jump (g changes near x by the mismatch of the new and the blended linear models). Then, if
    w > 0, it takes the exact gradient step on w/2 |q - g(x)|^2 over every prototype within the cutoff:
    with e = q - g(x) and psi_p = b_p / sum b,

        o_p += eta w psi_p e,     W_p += eta w psi_p e ((x - c_p) / d)^T.

    This moves g(x) by eta w S e with S = sum_p psi_p^2 (1 + |x - c_p|^2 / d^2) <= 1 + cutoff^2, so the
    error at x shrinks without overshoot while eta w (1 + cutoff^2) <= 1 and cannot grow while
    eta w (1 + cutoff^2) < 2. The default eta = 1 (the run's, docs/protocol.md) is guaranteed safe only for
    w <= 1 / (1 + cutoff^2), but S reaches its bound only with every neighbour near the cutoff, and the
    sample weights keep eta w S below 1 in practice; eta = 0.1 is safe for every w <= 1. A cap on eta w or
    normalising by S (NLMS) would make larger weights safe too, but would change the paper's learning
    dynamics, so the step is left plain.

    Speed: prototypes live in preallocated arrays doubled when full, on a spatial hash grid of cells
    ``cutoff * d`` wide over the first min(k, 3) coordinates (the position of a pose), so a query only
    looks at the 3^min(k, 3) cells around it and filters their prototypes by the k-D distance (exact: a
    k-D distance within the cutoff implies the 3-D one is); the nearest-prototype fallback searches
    growing shells of cells (past a few shells, the list of occupied cells) for k <= 3 and a forest of
    k-d trees over the centres for k > 3.
    Everything runs in numba without fastmath: the same calls give bit-identical results, also after
    :meth:`state` / :meth:`from_state` or :meth:`save` / :meth:`load`. It is a
    :class:`~gbds.learning.model.FastInverseModel`: the babbling loop drives it through :meth:`predict_into`
    and :meth:`update_unchecked`.

    Args:
        q_home: home posture q_home (n,) [rad or m], the initial g everywhere.
        n_task: k, the task-space dimension (1 to 6).
        radius: d [m], prototype spacing and width of the responsibilities (None: :meth:`resolve_defaults`).
        learning_rate: eta > 0, the size of the gradient step on each sample.
        cutoff: neighbours count within ``cutoff * d`` (None: :meth:`resolve_defaults`); 1 to 10 (at least
            d, so that the insertion test sees every prototype within d; at most 10, so that b_p >=
            exp(-50) never underflows).
        initial_capacity: prototypes allocated up front (grown by doubling).
    """

    def __init__(
        self,
        q_home: ArrayLike,
        n_task: int,
        radius: float | None = None,
        learning_rate: float = 1.0,
        cutoff: float | None = None,
        initial_capacity: int = 1024,
    ) -> None:
        try:
            shape = np.shape(q_home)
        except ValueError as exc:
            raise ShapeError(f"q_home must be a vector (n,): {exc}") from None
        if len(shape) != 1 or shape[0] < 1:
            raise ShapeError(f"q_home must be a non-empty vector (n,), got shape {shape}")
        self._q_home = np.array(as_vector(q_home, shape[0], "q_home"), order="C")
        self._k = task_dimension(n_task, MAX_TASK_DIM)
        cap = as_int(initial_capacity, "initial_capacity", minimum=1)
        defaults = self.resolve_defaults(self._k)
        self._d = positive_float(defaults["radius"] if radius is None else radius, "radius", "m")
        self._eta = positive_float(learning_rate, "learning_rate")
        self._cutoff = as_float(defaults["cutoff"] if cutoff is None else cutoff, "cutoff")
        if not 1.0 <= self._cutoff <= 10.0:
            raise InvalidInput(f"cutoff must be between 1 and 10 (in units of the radius), got {cutoff!r}")
        n = self._q_home.shape[0]
        a = axes_of(self._k)
        self._pad = pad_of(self._k)
        self._C, self._F, self._n = np.zeros((cap, a)), np.zeros((cap, n + n * a)), 0
        self._links, self._slots, self._table, self._cells, self._kd_order, self._kd_rows = _indexed(
            self._C, 0, self._k, self._cell()
        )

    @classmethod
    def resolve_defaults(cls, n_task: int) -> dict[str, float]:
        """The radius d [m] and neighbour cutoff [d] by default (None) of a map of k task dimensions.

        Args:
            n_task: k.

        Returns:
            ``radius`` and ``cutoff``: ``DEFAULT_RADIUS``, ``DEFAULT_CUTOFF`` for k <= 3, else the pose pair.
        """
        if n_task > 3:
            return {"radius": DEFAULT_POSE_RADIUS, "cutoff": DEFAULT_POSE_CUTOFF}
        return {"radius": DEFAULT_RADIUS, "cutoff": DEFAULT_CUTOFF}

    # --- properties -----------------------------------------------------------------------------------

    @property
    def n_task(self) -> int:
        """k, the task-space dimension."""
        return self._k

    @property
    def n_joints(self) -> int:
        """n, the number of joints."""
        return int(self._q_home.shape[0])

    @property
    def n_prototypes(self) -> int:
        """P, the number of prototypes."""
        return self._n

    @property
    def centres(self) -> FloatArray:
        """Prototype centres c_p (P, k) [m], a read-only view in insertion order."""
        view = self._C[: self._n, : self._k]
        view.flags.writeable = False
        return view

    @property
    def radius(self) -> float:
        """d [m]."""
        return self._d

    @property
    def learning_rate(self) -> float:
        """eta."""
        return self._eta

    @property
    def cutoff(self) -> float:
        """Neighbour cutoff in units of d."""
        return self._cutoff

    @property
    def q_home(self) -> FloatArray:
        """Home posture q_home (n,), a copy."""
        return self._q_home.copy()

    # --- prediction -------------------------------------------------------------------------------------

    def predict(self, x: ArrayLike) -> FloatArray:
        """g(x) for one target.

        Args:
            x: target x* (k,) [m].

        Returns:
            The command g(x) (n,) [rad or m], a new array.
        """
        out = np.empty(self._q_home.shape[0])
        self.predict_into(x, out)
        return out

    def predict_into(self, x: ArrayLike, out: FloatArray) -> FloatArray:
        """Write g(x) into ``out`` and return it: the allocation-free path of the loop.

        Args:
            x: target x* (k,) [m]; taken as is when it is a C-contiguous float64 array.
            out: a writable, C-contiguous float64 array (n,), overwritten with g(x) [rad or m].

        Returns:
            ``out``.
        """
        if type(out) is not np.ndarray or out.dtype is not _F64 or not _writable_c(out):
            raise InvalidInput("out must be a writable, C-contiguous float64 numpy array of shape (n,)")
        xv = _fast_vector(x, self._k, "x")
        if self._n == 0:  # the kernels assume P >= 1
            code = _check_x_out(xv, self._k, out, self._q_home.shape[0])
            if code == 0:
                out[:] = self._q_home
        else:
            code = _predict_kernel(xv, self._k, out, self._pad, *self._arguments())
        if code != 0:
            _raise_for(code, xv, self._k, self.n_joints, self._d, self._cutoff, out=out)
        return out

    def predict_batch(self, X: ArrayLike) -> FloatArray:
        """g for many targets at once (the same values as :meth:`predict` row by row).

        Args:
            X: targets x* (N, k) [m], one per row.

        Returns:
            The commands (N, n) [rad or m], row r = g(X[r]).
        """
        Xv = np.ascontiguousarray(as_matrix(X, self._k, "X"))
        if self._n == 0:
            return np.tile(self._q_home, (Xv.shape[0], 1))
        out = np.empty((Xv.shape[0], self._q_home.shape[0]))
        _predict_batch_kernel(Xv, out, self._pad, *self._arguments())
        return out

    # --- learning ---------------------------------------------------------------------------------------

    def update(self, x: ArrayLike, q: ArrayLike, weight: float) -> None:
        """One online step: insert a prototype at x if none lies within d, then the weighted gradient step.

        Args:
            x: the observed position (k,) [m] that the command reached.
            q: the command (n,) [rad or m].
            weight: the sample weight w, finite and >= 0 (0 only inserts).
        """
        w = as_float(weight, "weight")
        if not (math.isfinite(w) and w >= 0.0):
            raise InvalidInput(f"weight must be a finite number >= 0, got {weight!r}")
        self.update_unchecked(_fast_vector(x, self._k, "x"), _fast_vector(q, self._q_home.shape[0], "q"), w)

    def update_unchecked(self, x: FloatArray, q: FloatArray, weight: float) -> None:
        """:meth:`update` without Python-side checks: the allocation-free path of the loop.

        The kernel still rejects wrong lengths, NaN/inf and negative weights before changing anything.

        Args:
            x: the observed position (k,) [m], a C-contiguous float64 array.
            q: the command (n,) [rad or m], a C-contiguous float64 array.
            weight: the sample weight w >= 0, a float.
        """
        self.reserve(1)
        code = _update_kernel(x, q, weight, self._k, self._pad, self._q_home, *self._arguments(), self._eta)
        if code > 0:
            self._n += 1
            if code == _INSERTED_NEW_CELL:
                self._cells += 1
        elif code < 0:
            _raise_for(code, x, self._k, self.n_joints, self._d, self._cutoff, q=q, weight=weight)

    def _arguments(self) -> tuple[MapArrays, int, int, float, float]:
        """The map as its kernels take it (after its pad): its arrays (``MapArrays``), P, cells, d, cutoff."""
        arrays = (self._C, self._F, self._links, self._slots, self._kd_order, self._kd_rows, self._table)
        return arrays, self._n, self._cells, self._d, self._cutoff

    def reserve(self, extra: int) -> None:
        """Room for ``extra`` updates that each insert a prototype in a new cell: kernels that update the map
        in place (the compiled loop's) cannot grow its arrays, and their size never changes a result.

        Args:
            extra: the updates to make room for.
        """
        while self._n + extra > self._F.shape[0]:  # doubled, new rows zero (k <= 3 keeps an empty forest)
            old = (self._C, self._F, self._kd_order, self._kd_rows)
            new = [np.zeros((2 * a.shape[0] if a.shape[0] else 0, *a.shape[1:]), a.dtype) for a in old]
            for a, b in zip(old, new, strict=True):
                b[: self._n] = a[: self._n]
            self._C, self._F, self._kd_order, self._kd_rows = new
        while self._links.item(0, 0) + extra > self._links.shape[0]:  # item: a Python int, fast
            self._links, self._slots = grown_lists(self._links, self._slots)
        if self._links.item(0, 0) >= self._links.item(0, 1):  # the newest buckets lie apart from their lists
            self._links, self._slots = compacted_lists(self._links, self._slots, self._table, self._cells)
        while 4 * (self._cells + extra) > self._table.shape[0]:  # load <= 1/2 (2 size rows)
            self._table = _rehash(self._table, self._cells, self._table.shape[0])

    def kernel_arrays(self) -> tuple[LlmArrays, int, int]:
        """The map as the compiled loop's kernels take it: its own arrays, changed in place.

        Returns:
            (q_home, the map's arrays, [d, cutoff, eta], [k], the pad); the number of prototypes P; of grid
            cells.
        """
        params = np.array([self._d, self._cutoff, self._eta])
        arrays = (self._q_home, self._arguments()[0], params, np.array([self._k], dtype=np.int64), self._pad)
        return arrays, self._n, self._cells

    def set_counts(self, n_prototypes: int, cells: int) -> None:
        """Take the counts a kernel that updated :meth:`kernel_arrays` in place returned.

        Args:
            n_prototypes: the prototypes P now.
            cells: the grid cells now.
        """
        self._n, self._cells = int(n_prototypes), int(cells)

    def _cell(self) -> float:
        """The grid's cell edge [m]: the cutoff, widened by the rounding margin."""
        return self._cutoff * self._d * _CELL_MARGIN

    # --- persistence -----------------------------------------------------------------------------------

    def state(self) -> dict[str, NDArray[Any]]:
        """Copies of everything needed to continue bit for bit.

        The grid is not stored: :meth:`from_state` rebuilds it from the centres in index order, which
        reproduces its iteration order.

        Returns:
            Arrays by key (scalars 0-d): model ("LocalLinearMap"), version, q_home (n,), n_inputs (k),
            radius (d [m]), learning_rate (eta), cutoff, centres c (P, k) [m], offsets o (P, n) and
            slopes W (P, n, k).
        """
        return _state_arrays(
            self._q_home, self._k, self._d, self._eta, self._cutoff, self._C, self._F, self._n
        )

    @classmethod
    def from_state(cls, state: Mapping[str, ArrayLike]) -> Self:
        """The model :meth:`state` described.

        Args:
            state: what :meth:`state` returned (or :meth:`save` wrote).

        Returns:
            A model that continues exactly as the recorded one would.

        Raises:
            InvalidInput: if keys are missing, the arrays disagree or a value is out of range.
        """
        scalars = _checked_scalars(state)
        model = cls(
            state["q_home"],
            scalars["n_inputs"],
            radius=scalars["radius"],
            learning_rate=scalars["learning_rate"],
            cutoff=scalars["cutoff"],
        )
        model._C, model._F, model._n = _checked_rows(state, model.n_joints, model.n_task, model._cell())
        model._links, model._slots, model._table, model._cells, model._kd_order, model._kd_rows = _indexed(
            model._C, model._n, model._k, model._cell()
        )
        return model

    def save(self, path: PathLike) -> None:
        """Write :meth:`state` to ``path`` as an npz archive, atomically (``gbds._io.atomic_write_bytes``).

        Args:
            path: the file to (over)write; no suffix is added.
        """
        atomic_write_bytes(Path(path), npz_bytes(self.state()))

    @classmethod
    def load(cls, path: PathLike) -> Self:
        """The model :meth:`save` wrote.

        Args:
            path: the npz file.

        Returns:
            The model, continuing bit for bit.

        Raises:
            InvalidInput: naming the file if it cannot be read or holds no usable model state.
        """
        path = Path(path)
        state = _read_model_file(path)
        try:
            return cls.from_state(state)
        except InvalidInput as exc:
            raise InvalidInput(f"model file {path} is unusable: {exc}") from None
