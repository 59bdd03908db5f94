"""The one numba convention of gbds: every kernel is compiled with one of these three decorators.

No fastmath anywhere: results must be reproducible bit for bit. ``nogil`` lets the alpha shape's
tiles run in threads and costs nothing elsewhere; ``cache`` keeps the compiled code between processes.
"""

from __future__ import annotations

from typing import Any

import numba

__all__ = ["entry", "helper", "inlined", "passable"]

#: Kernels called from Python.
entry = numba.njit(cache=True, nogil=True)
#: Called only from kernels: no CPython wrapper, which saves compilation time.
helper = numba.njit(cache=True, nogil=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)  # type: ignore[call-overload]
#: For helpers inside loops that LLVM would not inline (numba passes each array as many scalars).
inlined = numba.njit(  # type: ignore[call-overload]
    cache=True, nogil=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, inline="always"
)


def passable(kernel: Any) -> Any:
    """Make a kernel that other kernels take as an argument keep numba's cache across processes.

    numba files a compiled kernel under the types of its arguments, and a kernel passed as an argument
    is typed by its dispatcher, which is pickled under a random id that a new process does not know: the
    cache would then never be hit (and may fail to save). Naming the dispatcher by its module and
    qualified name instead lets every process find it. A dispatcher already named keeps its name.

    Args:
        kernel: a numba dispatcher.

    Returns:
        The same dispatcher.
    """
    if getattr(kernel, "_MemoMixin__uuid", False) is None:
        py_func = kernel.py_func
        kernel._set_uuid(f"gbds-kernel:{py_func.__module__}.{py_func.__qualname__}")
    return kernel
