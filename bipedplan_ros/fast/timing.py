# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""How much earlier the next touchdown must come, compiled (:mod:`bipedplan_ros.online.timing`).

:func:`timing_shift_kernel` is :func:`~bipedplan_ros.online.timing.timing_shift_reference` step
for step: the exact interval of ``s`` when only moving targets have free variables, else the
bisection of the latest touchdown that works (after a scan when the earliest does not); each
test is :func:`~.qp.zonotope_interval`. In Python it took ~9-13 us per replan that asks (a first
step at the edge of its ranges), most of it the calls around one zonotope test.

:func:`timing_adaptation` is the whole check of a replan at once (:meth:`~bipedplan_ros.online.
solver.Solver._adapt_timing` in Python: the bounds of :func:`~bipedplan_ros.online.timing.
timing_bounds`, the moving targets' weights, :func:`~bipedplan_ros.online.timing.timing_room`,
this shift and whether it is worth one); its constants per horizon are one array
(:func:`timing_constants`).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_helper, kernel, M, T, V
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


# Layout of :func:`timing_adaptation`'s constants: the first step's window (lo, hi of its length,
# of its width), the free steps, the first free transition, the shortest step, the weight
# shift's duration, the freeze lead, omega, then online.timing's EDGE, SCAN_POINTS,
# TIMING_BISECTIONS, LIMIT_MARGIN, MIN_SHIFT and LEAD_MARGIN.
C_WINDOW = 0
C_FREE, C_FIRST, C_MIN_STEP, C_D, C_LEAD, C_OMEGA = range(4, 10)
C_EDGE, C_SCAN, C_BISECT, C_MARGIN, C_MIN_SHIFT, C_LEAD_MARGIN = range(10, 16)


def timing_constants(window: tuple[float, float, float, float], n_free: int, first_free: int,
                     min_step_duration: float, d: float, lead: float, omega: float,
                     rules: tuple[float, ...]) -> np.ndarray:
    """:func:`timing_adaptation`'s constants (layout above; ``rules`` the last six)."""
    return np.array((*window, n_free, first_free, min_step_duration, d, lead, omega, *rules),
                    dtype=float)


@kernel(f'float64(float64, boolean, {V}, {V}, {M}, {V}, {T}, {V}, {V}, {V}, {V})')
def timing_adaptation(t: float, feasible: bool, a: np.ndarray, psi: np.ndarray, e_mat: np.ndarray,
                      beta: np.ndarray, bmat: np.ndarray, lb: np.ndarray, ub: np.ndarray,
                      times: np.ndarray, consts: np.ndarray) -> float:
    """[s] How much earlier the next touchdown comes after the solution ``a`` (0: it stays).

    ``feasible``: whether ``a`` is bounded; ``psi``, ``e_mat``, ``beta`` its weights and equality,
    ``bmat`` the targets' maps, ``lb``, ``ub`` the bounds it was solved within, ``times`` the
    transitions, ``consts`` :func:`timing_constants`. A bounded plan keeps its timing while its
    first step is inside the window; else the limits its timing is chosen for are the QP's (not
    bounded) or the step ranges shrunk to LIMIT_MARGIN, and the shift counts when it is one
    (not bounded) or between MIN_SHIFT and the room.
    """
    n = lb.shape[0]
    lower = np.empty(n)
    upper = np.empty(n)
    for j in range(n):
        lower[j] = lb[j]
        upper[j] = ub[j]
    if feasible:
        if (consts[C_WINDOW] < a[0] < consts[C_WINDOW + 1]
                and consts[C_WINDOW + 2] < a[1] < consts[C_WINDOW + 3]):
            return 0.0
        margin = consts[C_MARGIN]
        for j in range(2 * int(consts[C_FREE])):
            centre = 0.5 * (lb[j] + ub[j])
            half = 0.5 * (ub[j] - lb[j])
            lower[j] = centre - margin * half
            upper[j] = centre + margin * half
    first = int(consts[C_FIRST])
    moving = np.zeros((2, n))
    for k in range(first + 1, psi.shape[0]):
        pk = psi[k]
        if pk != 0.0:
            for ax in range(2):
                for j in range(n):
                    moving[ax, j] += pk * bmat[k, ax, j]
    # The room (online.timing.timing_room)
    lead = consts[C_LEAD]
    prev_time = times[first - 1] if first > 0 else t
    earliest = max(prev_time + consts[C_MIN_STEP],
                   t + lead + consts[C_LEAD_MARGIN] if lead > 0.0 else t)
    if consts[C_D] > 0.0 and first > 0:
        earliest = max(earliest, prev_time + consts[C_D])
    room = times[first] - earliest
    shift = timing_shift_kernel(room, consts[C_OMEGA], e_mat, beta, lower, upper, moving,
                                consts[C_EDGE], int(consts[C_SCAN]), int(consts[C_BISECT]))
    if (consts[C_MIN_SHIFT] < shift < room) if feasible else shift > 0.0:
        return shift
    return 0.0
