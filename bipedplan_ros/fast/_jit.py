# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""How the kernels are compiled: once, at import, with one fixed signature each.

A replan works on a dozen numbers, where numpy's per-call cost and Python's per-operation
cost would dominate the few hundred flops it needs; so its loops are compiled by numba
(cached on disk in ``__pycache__`` after the first import). Every kernel is also plain
Python, which runs when numba is missing (the same results, much slower) or under
``NUMBA_DISABLE_JIT=1`` for debugging.

For developers: numba keys a kernel's disk cache on its own source file only. A helper inlined
from another file (``fast.qp``'s settle into ``fast.replan``'s kernels) that changes leaves the
old code in the caller's cache until that file changes too: delete ``__pycache__/*.nbi`` and
``*.nbc`` under ``bipedplan_ros/fast`` after such an edit (an install writes every file anew).
"""

from __future__ import annotations

import os
from typing import Any, Callable
import warnings

try:
    import numba
except ImportError:                        # pragma: no cover - numba is a dependency
    numba = None
    warnings.warn('numba is not installed: bipedplan runs its kernels as plain Python '
                  '(the same results, ~100x slower)', RuntimeWarning, stacklevel=2)

COMPILED = numba is not None and os.environ.get('NUMBA_DISABLE_JIT', '0') in ('', '0')

V = 'float64[::1]'          # C-contiguous float64 arrays of 1, 2 and 3 dimensions
M = 'float64[:, ::1]'
T = 'float64[:, :, ::1]'


def kernel(signature: Any) -> Callable[[Callable], Callable]:
    """Compile with the explicit ``signature``.

    When the module is imported (from the disk cache after the first time): nothing compiles later,
    in a control loop, and an argument of another type (a strided view, an int array) is refused
    with a TypeError instead of compiling a second version.
    """
    if numba is None:
        return lambda function: function
    return numba.njit(signature, cache=True, nogil=True)


def inline_helper(function: Callable) -> Callable:
    """A helper of kernels, compiled into each kernel that calls it (no signature)."""
    if numba is None:
        return function
    return numba.njit(cache=True, nogil=True)(function)


def direct(function: Callable) -> Callable:
    """A kernel's compiled entry, without numba's dispatch of its one signature.

    For calls in a replan's path whose arguments are the planner's own buffers, of the kernel's
    exact types: the dispatch (matching every argument's type, ~0.05 us per array, ~1 us for a
    replan's twenty) is left out, and with it the TypeError for an argument of another type,
    which would be misread instead (a strided view, an int array). The kernel itself where
    there is no compiled entry (plain Python; a numba without ``overloads``).
    """
    try:
        (signature,) = function.signatures
        return function.overloads[signature].entry_point
    except (AttributeError, KeyError, TypeError, ValueError):
        return function
