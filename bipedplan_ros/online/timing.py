# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Timing adaptation: the next touchdown earlier.

When no footholds within the limits can keep the CoM bounded — eq. (13) of the paper, generalised
to the limits.

Moving the next touchdown (and every later one) earlier by ``d`` scales the boundedness
weights of the targets that move by ``1/s``, :math:`s = e^{-\omega d}`: with
:math:`E_{moving}` their part of :math:`E`, the limits allow the equality when
:math:`s\beta` lies in the zonotope of :math:`E_{moving} + s(E - E_{moving})`. When only
moving targets have free variables that is an exact interval of ``s``; otherwise (the free
first ZMP move of a walk from standing does not move) the latest touchdown that works is
bisected (from the earliest, or, when the limits rule that one out too, from the latest of
SCAN_POINTS touchdowns between that works).
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple

import numpy as np

from ..fast._jit import COMPILED
from ..fast.qp import zonotope_interval
from ..fast.timing import (C_BISECT, C_D, C_EDGE, C_FIRST, C_FREE, C_LEAD, C_LEAD_MARGIN,
                           C_MARGIN, C_MIN_SHIFT, C_MIN_STEP, C_OMEGA, C_SCAN, C_WINDOW,
                           timing_constants, timing_shift_kernel)

TIMING_BISECTIONS = 30   # bisection steps of the touchdown time when it is not exact
SCAN_POINTS = 16         # touchdown times tried when the earliest does not work (bisection)
EDGE = 1e-3              # relative slack kept from the edge of the limits (~0.3 ms earlier)
# A walk whose next step needs the whole range of a step limit is at the edge of what its
# steps can catch: at that pace it can never slow down (the capture point runs as far per
# step as the step reaches), so it would run on past its goal, or drift sideways. An earlier
# touchdown lets it slow down: the next touchdown comes as much earlier as steps within
# LIMIT_MARGIN of each range (shrunk about its centre) need.
LIMIT_MARGIN = 0.9       # [-] share of each step range a walk keeps in reserve
MIN_SHIFT = 2e-3         # [s] smaller touchdown shifts for the reserve are not worth a replan
LEAD_MARGIN = 1e-6       # [s] how far beyond a lead a moved touchdown stays (timing_room)
AT_LIMIT = 1e-7          # [m] a step this close to a limit needs the edge of its range


def first_step_window(lb: np.ndarray, ub: np.ndarray) -> tuple[float, float, float, float]:
    """The first step's length and width ranges shrunk by AT_LIMIT, as floats (lo, hi, lo, hi).

    Within them the step does not need the edge of its range (:func:`timing_bounds`); fixed with
    the QP's limits, so made once per horizon.
    """
    lo_along, lo_lateral = lb[:2].tolist()
    hi_along, hi_lateral = ub[:2].tolist()
    return (lo_along + AT_LIMIT, hi_along - AT_LIMIT, lo_lateral + AT_LIMIT,
            hi_lateral - AT_LIMIT)


def timing_bounds(sol: object, lb: np.ndarray, ub: np.ndarray, n_free: int,
                  window: tuple[float, float, float, float] | None = None
                  ) -> tuple[np.ndarray, np.ndarray] | None:
    """The bounds the next touchdown's timing is chosen for.

    The QP's when the solve is not feasible; the step ranges shrunk to LIMIT_MARGIN when the first
    step needs the edge of its length or width range (outside ``window``, default
    :func:`first_step_window` of the limits); None when the timing stays.
    """
    if not sol.feasible:
        return lb, ub
    # (To well above rounding: the same decision whichever solver found the minimiser; on
    # floats: this runs at every replan.)
    along, lateral = sol.a[:2].tolist()
    lo_along, hi_along, lo_lateral, hi_lateral = window or first_step_window(lb, ub)
    if lo_along < along < hi_along and lo_lateral < lateral < hi_lateral:
        return None
    lb, ub = lb.copy(), ub.copy()
    steps = slice(0, 2 * n_free)
    centre, half = 0.5 * (lb[steps] + ub[steps]), 0.5 * (ub[steps] - lb[steps])
    lb[steps], ub[steps] = centre - LIMIT_MARGIN * half, centre + LIMIT_MARGIN * half
    return lb, ub


def timing_shift(room: float, omega: float, e_mat: np.ndarray, beta: np.ndarray,
                 lb: np.ndarray, ub: np.ndarray, e_moving: np.ndarray) -> float:
    """How much earlier [s] the next touchdown must be for the CoM to stay bounded.

    At most ``room`` (module docstring); ``room`` when even that does not suffice (not capturable:
    the earliest touchdown helps most). Compiled (:func:`~bipedplan_ros.fast.timing.
    timing_shift_kernel`) when numba is there; :func:`timing_shift_reference` is the same.
    """
    if room <= 0.0:
        return 0.0
    if COMPILED:
        return timing_shift_kernel(
            room, omega, np.ascontiguousarray(e_mat, dtype=float),
            np.ascontiguousarray(beta, dtype=float), np.ascontiguousarray(lb, dtype=float),
            np.ascontiguousarray(ub, dtype=float), np.ascontiguousarray(e_moving, dtype=float),
            EDGE, SCAN_POINTS, TIMING_BISECTIONS)
    return timing_shift_reference(room, omega, e_mat, beta, lb, ub, e_moving)


def timing_shift_reference(room: float, omega: float, e_mat: np.ndarray, beta: np.ndarray,
                           lb: np.ndarray, ub: np.ndarray, e_moving: np.ndarray) -> float:
    """:func:`timing_shift` in Python, step for step (the tests compare)."""
    if room <= 0.0:
        return 0.0
    s_min = math.exp(-omega * room)
    e_mat = np.ascontiguousarray(e_mat, dtype=float)
    e_moving = np.ascontiguousarray(e_moving, dtype=float)
    beta = np.ascontiguousarray(beta, dtype=float)
    lb = np.ascontiguousarray(lb, dtype=float)
    ub = np.ascontiguousarray(ub, dtype=float)
    still = e_mat - e_moving
    zero = np.zeros(2)
    if np.abs(still).max() <= 1e-12 * np.abs(e_mat).max():
        lo, hi = zonotope_interval(e_mat, lb, ub, beta, zero)
        if hi < lo or hi < s_min:
            s = s_min
        else:
            s = min(1.0, hi * (1.0 - EDGE))
            if s < lo:
                s = 0.5 * (lo + hi)
        return -math.log(s) / omega if s < 1.0 else 0.0

    def works(s: float) -> bool:
        lo, hi = zonotope_interval(e_moving + s * still, lb, ub, beta, zero)
        return lo <= s <= hi

    if works(1.0):
        return 0.0
    low = s_min
    if not works(low):
        # The earliest touchdown can fail where a later one works: when the limits also rule
        # out steps too short for so early a touchdown. Look for one between.
        low = next((s for s in _scan(s_min) if works(s)), None)
        if low is None:
            return room
    good = bisect_boundary(works, low, 1.0, TIMING_BISECTIONS)
    # Keep the slack the exact interval keeps: a plan on the very edge of the limits is a
    # degenerate QP.
    inner = good * (1.0 - EDGE)
    return -math.log(inner if inner >= low and works(inner) else good) / omega


def _scan(s_min: float) -> list[float]:
    """SCAN_POINTS values of ``s`` evenly inside (s_min, 1), the latest touchdown first."""
    step = (1.0 - s_min) / (SCAN_POINTS + 1)
    return [1.0 - k * step for k in range(1, SCAN_POINTS + 1)]


def bisect_boundary(holds: Callable[[float], bool], good: float, bad: float,
                    iterations: int) -> float:
    """The end of the interval where ``holds`` is true.

    Between ``good`` (where it holds) and ``bad`` (where it does not), to ``|bad - good| /
    2^iterations``; returns a point where it holds.
    """
    return bisect_bracket(holds, good, bad, iterations)[0]


def bisect_bracket(holds: Callable[[float], bool], good: float, bad: float,
                   iterations: int) -> tuple[float, float]:
    """:func:`bisect_boundary`'s last bracket: (a point where it holds, one where it does not)."""
    for _ in range(iterations):
        mid = 0.5 * (good + bad)
        if holds(mid):
            good = mid
        else:
            bad = mid
    return good, bad


def timing_room(t: float, times: np.ndarray, first_free: int, min_step_duration: float,
                window: float, lead: float = 0.0) -> float:
    """[s] How much earlier the touchdown of transition ``first_free`` (at ``times``) can come.

    Not before ``min_step_duration`` after the previous one, nor before its weight shift ends, nor
    before ``lead`` from now (``foothold_freeze_time``: a swing foot cannot be sent to a new
    foothold it would reach sooner). With a lead the touchdown stays :data:`LEAD_MARGIN` beyond
    it: the solve that follows the shift still places that foothold (the walk freezes
    footholds that land within the lead), so what freezes is the foothold of the new timing.
    """
    prev_time = float(times[first_free - 1]) if first_free > 0 else t
    earliest = max(prev_time + min_step_duration, t + lead + LEAD_MARGIN if lead > 0.0 else t)
    if window > 0.0 and first_free > 0:
        earliest = max(earliest, prev_time + window)
    return float(times[first_free]) - earliest


def adaptation_constants(window: tuple[float, float, float, float], n_free: int,
                         first_free: int, params: object, d: float) -> np.ndarray:
    """The constants of the compiled timing check of a horizon.

    (:func:`~bipedplan_ros.fast.timing.timing_adaptation`: ``window`` its first step's
    (:func:`first_step_window`), ``n_free`` free steps from transition ``first_free``, planned with
    ``params``, weight shifts of ``d``.)
    """
    return timing_constants(window, n_free, first_free, params.min_step_duration, d,
                            params.foothold_freeze_time, params.omega,
                            (EDGE, SCAN_POINTS, TIMING_BISECTIONS, LIMIT_MARGIN, MIN_SHIFT,
                             LEAD_MARGIN))


class _Solved(NamedTuple):
    """What :func:`timing_bounds` reads of a solution."""

    a: np.ndarray
    feasible: bool


def timing_adaptation_reference(t: float, feasible: bool, a: np.ndarray, psi: np.ndarray,
                                e_mat: np.ndarray, beta: np.ndarray, bmat: np.ndarray,
                                lb: np.ndarray, ub: np.ndarray, times: np.ndarray,
                                consts: np.ndarray) -> float:
    """:func:`~bipedplan_ros.fast.timing.timing_adaptation` by the functions of this module.

    (The tests compare; ``consts`` of :func:`adaptation_constants`, which hold this module's
    rules.)
    """
    assert (consts[C_EDGE], consts[C_SCAN], consts[C_BISECT], consts[C_MARGIN],
            consts[C_MIN_SHIFT], consts[C_LEAD_MARGIN]) == (
        EDGE, SCAN_POINTS, TIMING_BISECTIONS, LIMIT_MARGIN, MIN_SHIFT, LEAD_MARGIN)
    window = tuple(float(x) for x in consts[C_WINDOW:C_WINDOW + 4])
    bounds = timing_bounds(_Solved(a, feasible), lb, ub, int(consts[C_FREE]), window)
    if bounds is None:
        return 0.0
    first = int(consts[C_FIRST])
    moving = np.tensordot(psi[first + 1:], bmat[first + 1:], axes=1)
    room = timing_room(t, times, first, consts[C_MIN_STEP], consts[C_D], consts[C_LEAD])
    shift = timing_shift_reference(room, consts[C_OMEGA], e_mat, beta, *bounds, moving)
    # (Keeping a reserve is worth a new timing only where it gets one: at the very edge the
    # solvers' verdicts would depend on their start.)
    return shift if (shift > 0.0 if not feasible else MIN_SHIFT < shift < room) else 0.0
