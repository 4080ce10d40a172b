# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The measured CoM state a replan starts from, checked."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..core.constants import MAX_POSITION, MAX_SPEED
from ..core.lip import check_state, require_finite
from ..exceptions import InvalidInput
from ..fast.state import state_rows

State = tuple[float, np.ndarray, np.ndarray, np.ndarray]


def checked_state(t: Any, position: Any, velocity: Any, omega: float) -> State:
    """``(t, position, velocity, capture point)`` checked.

    Finite, (x, y) pairs, within MAX_POSITION and MAX_SPEED (:class:`InvalidInput` naming what is
    wrong otherwise).
    """
    # The usual case, 1-D float64 arrays of finite numbers, in one compiled check whose
    # output rows are the three arrays. The kernel refuses other types with a TypeError
    # (and, run as plain Python, fails on them somehow): the careful path converts and
    # checks those.
    try:
        t_value = float(t)
    except (TypeError, ValueError):
        t_value = math.nan
    if math.isfinite(t_value):
        rows = np.empty((3, 2))
        try:
            fine = state_rows(position, velocity, omega, MAX_POSITION, MAX_SPEED, rows)
        except (TypeError, ValueError, AttributeError, IndexError):
            fine = False
        if fine:
            return t_value, rows[0], rows[1], rows[2]     # (indexing: unpacking is slower)
    return _careful(t, position, velocity, omega)


def _careful(t: Any, position: Any, velocity: Any, omega: float) -> State:
    """The checks that name what is wrong."""
    (t,) = require_finite(time=t)
    try:
        pos = np.asarray(position, dtype=float).reshape(2)
        vel = np.asarray(velocity, dtype=float).reshape(2)
    except (TypeError, ValueError):
        raise InvalidInput(f'CoM position and velocity must be (x, y) pairs, got '
                           f'{position!r}, {velocity!r}') from None
    for axis in range(2):
        check_state(pos[axis], vel[axis])
    if np.abs(pos).max() > MAX_POSITION:
        raise InvalidInput(f'CoM position {pos.tolist()} is absurd (beyond {MAX_POSITION:g} m)')
    if np.abs(vel).max() > MAX_SPEED:
        raise InvalidInput(f'CoM velocity {vel.tolist()} is absurd (beyond {MAX_SPEED:g} m/s)')
    return t, pos.copy(), vel.copy(), pos + vel / omega
