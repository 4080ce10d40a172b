# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What a kernel reports: one enumeration, each code meaning one thing."""

from __future__ import annotations

from enum import IntEnum


class Status(IntEnum):
    """Result codes of the kernels."""

    OK = 0
    NOT_MINIMISER = 1   # a parametric solve whose held limits are not the minimiser's
    SINGULAR = 2        # a factorisation with fewer than two free variables or no pivot
    OVERLAP = 3         # piece tables: a transition begins before the previous one ended
    TOO_FAR = 4         # piece tables: e^{omega |tau - t_ref|} would not be exact
    BAD_SCRATCH = 5     # a scratch buffer not of the layout's length
    NOT_BOUNDED = 6     # no point within the bounds meets the boundedness equality
    NOT_CONVERGED = 7   # an iterative solve that did not converge (or meet the equality)


# (Plain ints for the compiled code, which folds module-level ints as constants.)
OK = int(Status.OK)
NOT_MINIMISER = int(Status.NOT_MINIMISER)
SINGULAR = int(Status.SINGULAR)
OVERLAP = int(Status.OVERLAP)
TOO_FAR = int(Status.TOO_FAR)
BAD_SCRATCH = int(Status.BAD_SCRATCH)
NOT_BOUNDED = int(Status.NOT_BOUNDED)
NOT_CONVERGED = int(Status.NOT_CONVERGED)
