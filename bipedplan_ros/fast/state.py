# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The usual measured CoM state checked and turned into the replan's rows, compiled.

Most states are finite float64 (x, y) arrays within the limits; for those one compiled call
checks them and makes the three rows the replan uses. Anything else goes to the careful
check of :mod:`bipedplan_ros.online.state`, which names what is wrong.
"""

from __future__ import annotations

import numpy as np

from ._jit import kernel, M, V


@kernel(f'boolean({V}, {V}, float64, float64, float64, {M})')
def state_rows(position: np.ndarray, velocity: np.ndarray, omega: float, max_position: float,
               max_speed: float, out: np.ndarray) -> bool:
    """The usual CoM state (finite, (x, y), not absurd) as rows of ``out`` (3, 2).

    Position, velocity, capture point x + v / omega. False (``out`` undefined) for anything else.
    """
    if position.shape[0] != 2 or velocity.shape[0] != 2:
        return False
    for a in range(2):
        x = position[a]
        v = velocity[a]
        if not (abs(x) <= max_position and abs(v) <= max_speed):    # (NaN fails too)
            return False
        out[0, a] = x
        out[1, a] = v
        out[2, a] = x + v / omega
    return True


def state_rows_reference(position: np.ndarray, velocity: np.ndarray, omega: float,
                         max_position: float, max_speed: float) -> np.ndarray | None:
    """:func:`state_rows` with numpy: the rows, or None."""
    pos, vel = np.asarray(position, dtype=float), np.asarray(velocity, dtype=float)
    if pos.shape != (2,) or vel.shape != (2,):
        return None
    if not (np.all(np.abs(pos) <= max_position) and np.all(np.abs(vel) <= max_speed)):
        return None
    return np.array([pos, vel, pos + vel / omega])
