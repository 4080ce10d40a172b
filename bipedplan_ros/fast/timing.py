# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""How much earlier the next touchdown must come, compiled (:mod:`bipedplan_ros.online.timing`).

:func:`timing_shift_kernel` is :func:`~bipedplan_ros.online.timing.timing_shift_reference` step
for step: the exact interval of ``s`` when only moving targets have free variables, else the
bisection of the latest touchdown that works (after a scan when the earliest does not); each
test is :func:`~.qp.zonotope_interval`. In Python it took ~9-13 us per replan that asks (a first
step at the edge of its ranges), most of it the calls around one zonotope test.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_helper, kernel, M, V
from .qp import zonotope_interval


@inline_helper
def _works(s: float, e_moving: np.ndarray, still: np.ndarray, lb: np.ndarray, ub: np.ndarray,
           beta: np.ndarray, scaled: np.ndarray, zero: np.ndarray) -> bool:
    """The limits allow the equality with the moving targets' weights scaled by ``1 / s``."""
    n = e_moving.shape[1]
    for ax in range(2):
        for j in range(n):
            scaled[ax, j] = e_moving[ax, j] + s * still[ax, j]
    lo, hi = zonotope_interval(scaled, lb, ub, beta, zero)
    return lo <= s <= hi


@kernel(f'float64(float64, float64, {M}, {V}, {V}, {V}, {M}, float64, int64, int64)')
def timing_shift_kernel(room: float, omega: float, e_mat: np.ndarray, beta: np.ndarray,
                        lb: np.ndarray, ub: np.ndarray, e_moving: np.ndarray, edge: float,
                        scan_points: int, bisections: int) -> float:
    """[s] How much earlier the next touchdown must be (at most ``room``; module docstring)."""
    if room <= 0.0:
        return 0.0
    s_min = math.exp(-omega * room)
    n = e_mat.shape[1]
    still = np.empty((2, n))
    biggest_still = 0.0
    biggest = 0.0
    for ax in range(2):
        for j in range(n):
            still[ax, j] = e_mat[ax, j] - e_moving[ax, j]
            biggest_still = max(biggest_still, abs(still[ax, j]))
            biggest = max(biggest, abs(e_mat[ax, j]))
    zero = np.zeros(2)
    if biggest_still <= 1e-12 * biggest:
        lo, hi = zonotope_interval(e_mat, lb, ub, beta, zero)
        if hi < lo or hi < s_min:
            s = s_min
        else:
            s = min(1.0, hi * (1.0 - edge))
            if s < lo:
                s = 0.5 * (lo + hi)
        return -math.log(s) / omega if s < 1.0 else 0.0
    scaled = np.empty((2, n))
    if _works(1.0, e_moving, still, lb, ub, beta, scaled, zero):
        return 0.0
    low = s_min
    if not _works(low, e_moving, still, lb, ub, beta, scaled, zero):
        step = (1.0 - s_min) / (scan_points + 1)
        found = False
        for k in range(1, scan_points + 1):
            s = 1.0 - k * step
            if _works(s, e_moving, still, lb, ub, beta, scaled, zero):
                low = s
                found = True
                break
        if not found:
            return room
    good, bad = low, 1.0
    for _ in range(bisections):
        mid = 0.5 * (good + bad)
        if _works(mid, e_moving, still, lb, ub, beta, scaled, zero):
            good = mid
        else:
            bad = mid
    inner = good * (1.0 - edge)
    if inner >= low and _works(inner, e_moving, still, lb, ub, beta, scaled, zero):
        return -math.log(inner) / omega
    return -math.log(good) / omega
