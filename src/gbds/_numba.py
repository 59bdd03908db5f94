"""The one numba convention of gbds: every kernel is compiled with one of these four decorators.

No fastmath anywhere: results must be reproducible bit for bit. ``nogil`` lets the alpha shape's
tiles run in threads and costs nothing elsewhere; ``cache`` keeps the compiled code between processes.
"""

from __future__ import annotations

import numba

__all__ = ["entry", "helper", "higher_order", "inlined"]

#: Kernels called from Python.
entry = numba.njit(cache=True, nogil=True)
#: Called only from kernels: no CPython wrapper, which saves compilation time.
helper = numba.njit(cache=True, nogil=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)  # type: ignore[call-overload]
#: For helpers inside loops that LLVM would not inline (numba passes each array as many scalars).
inlined = numba.njit(  # type: ignore[call-overload]
    cache=True, nogil=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, inline="always"
)

#: For kernels that take other kernels as arguments: inlined into a cached caller that names those kernels
#: as its globals, never cached themselves (numba would file them under the argument kernels' dispatchers,
#: which a new process cannot find again).
higher_order = numba.njit(  # type: ignore[call-overload]
    nogil=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, inline="always"
)
