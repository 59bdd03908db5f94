"""The one numba convention of gbds: every kernel is compiled with one of these five decorators.

No fastmath anywhere: results must be reproducible bit for bit. ``nogil`` lets the alpha shape's
tiles run in threads and costs nothing elsewhere; ``cache`` keeps the compiled code between processes.
"""

from __future__ import annotations

import numba

__all__ = ["entry", "helper", "higher_order", "inlined", "lean"]

#: Kernels called from Python.
entry = numba.njit(cache=True, nogil=True)
#: Called only from kernels: no CPython wrapper, which saves compilation time.
helper = numba.njit(cache=True, nogil=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)  # type: ignore[call-overload]
#: :data:`helper` without numba's runtime (its private ``_nrt`` option), for kernels that take and pass
#: many arrays and allocate none: no array created, no slice or row assignment (numba may copy its source
#: through a temporary), no message formatted in an error. numba counts references of every array a
#: kernel binds (an argument, an inlined kernel's parameter, a view) with an atomic operation, and prunes
#: the counts only within simple control flow: the advancement paid about 350 increments and 430
#: decrements a segment (docs/performance.md). Here the caller's references keep the arrays alive for the
#: call, and the kernels it calls compile the same way (numba passes the option down to kernels that do
#: not set it).
lean = numba.njit(  # type: ignore[call-overload]
    cache=True, nogil=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, _nrt=False
)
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
