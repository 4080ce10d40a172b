# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""A replan between touchdowns in one compiled call.

Between touchdowns a replan is: the boundedness weights at t
(:func:`~.unit.boundedness_weights`), the parametric solve for the limits held last time
(:func:`~.qp.parametric_solve`), the plan's ZMP values and footholds as an affine map of
the solution (:func:`~.pieces.affine_rows`), and the plan's piece tables from the measured
state (:func:`~.pieces.piece_tables`). Entering a compiled call costs about as much as a
handful of those operations, so they are one call; its arguments travel in four groups
(plain tuples: a named tuple costs more to pass than its arrays):

- ``state`` = (position (2,), velocity (2,), capture point (2,)) at ``t``;
- ``horizon`` = (transition times (K,), unit constants, rows base (R, 2), rows map
  (R', 2, n)): fixed between touchdowns;
- ``factor`` = (q, fac, limits (4, n), n, tolerance): of the held limits
  (:func:`~.qp.factor_limits`);
- ``out`` = (scratch, rows (R, 2), sources): written; ``scratch`` laid out as
  :func:`scratch_layout` says.

The same steps one by one are the reference (the tests compare them). The planner calls
:func:`replan_walk`: the same, and what the replan does with the rows before it makes the
plan, in the same call (one compiled call less per replan): the walk's later footholds kept
within reach of the adapted ones (:func:`~.tail.project_tail`) and whether the first step
is clear of the edges of its ranges (then the timing stays: :mod:`bipedplan_ros.online.
timing`). Its ``walk`` group, fixed between touchdowns:

- ``walk`` = (tail's footholds asked for (T, 2), their step frames (T, 3), the walk's
  constants (:func:`walk_constants`), the first tail row of ``rows`` (after the K + 1 ZMP
  values and the footholds listed before the tail), the index from which the tail is
  settled).

A planner without caches takes the steps one by one (the lockstep tests compare them).
"""

from __future__ import annotations

import numpy as np

from ._jit import inline_helper, kernel, numba
from .closest import active_set, boundedness_rows, closest_plan
from .pieces import affine_rows, piece_tables
from .qp import parametric_solve, settle_point
from .status import BAD_SCRATCH, NOT_CONVERGED, NOT_MINIMISER, OK
from .tail import project_tail
from .unit import boundedness_weights, D


@kernel('UniTuple(int64, 6)(int64, int64, boolean)')
def scratch_layout(k: int, n: int, cubic: bool) -> tuple[int, int, int, int, int, int]:
    """Where the replan's ``scratch`` holds what.

    For K = ``k`` transitions and n variables (the one statement of it, for the kernel and its
    caller): psi (K + 1) first, then the offsets of a (n), E by rows (2 n), (beta0, beta1, r0, r1),
    the breaks (K, 2 K for the cubic), the piece starts (2 K + 1 for the cubic, none for the step),
    and the length.
    """
    n_breaks = 2 * k if cubic else k
    o_a = k + 1
    o_e = o_a + n
    o_out = o_e + 2 * n
    o_breaks = o_out + 4
    o_starts = o_breaks + n_breaks
    return o_a, o_e, o_out, o_breaks, o_starts, o_starts + (n_breaks + 1 if cubic else 0)


def _types() -> tuple:
    """numba's types of the replan kernels' arguments (module docstring).

    ``(types, v, m, c, state, horizon, factor, walk, out)``: the 1-, 2-, 3-D float64 arrays and
    the groups every replan kernel shares.
    """
    t = numba.types
    v, m, c = t.float64[::1], t.float64[:, ::1], t.float64[:, :, ::1]
    return (t, v, m, c, t.UniTuple(v, 3), t.Tuple((v, v, m, c)),
            t.Tuple((m, v, m, t.int64, t.float64)), t.Tuple((m, m, v, t.int64, t.int64)),
            t.Tuple((v, m, c)))


def _signature() -> object:
    """The replan kernel's argument groups as numba types (None without numba)."""
    if numba is None:
        return None
    t, _, _, _, state, horizon, factor, _, out = _types()
    return t.int64(t.float64, state, horizon, factor, out)


@inline_helper
def _rows_and_tables(t: float, state: tuple, horizon: tuple, out: tuple, a: np.ndarray,
                     o_breaks: int, o_starts: int, size: int) -> int:
    """The plan's rows of the solution ``a`` and its piece tables from the state (their status)."""
    position, velocity = state[0], state[1]
    times, consts, rows_base, rows_map = horizon
    scratch, rows, sources = out
    affine_rows(rows_base, rows_map, a, rows)
    return piece_tables(times, rows, t, t, position, velocity, consts,
                        scratch[o_breaks:o_starts], scratch[o_starts:size], sources)


@kernel(_signature())
def replan_step(t: float, state: tuple, horizon: tuple, factor: tuple, out: tuple) -> int:
    """One replan (module docstring).

    Returns OK; NOT_MINIMISER when the held limits are not the minimiser's (the rest unwritten: the
    exact solver decides); BAD_SCRATCH when ``scratch`` is not of the layout's length; OVERLAP or
    TOO_FAR when only the tables failed (the plan then evaluates by the reference form).
    """
    x_u = state[2]
    times, consts = horizon[0], horizon[1]
    q, fac, limits, n, tol = factor
    scratch = out[0]
    o_a, o_e, o_out, o_breaks, o_starts, size = scratch_layout(times.shape[0], n,
                                                               consts[D] > 0.0)
    if scratch.shape[0] != size:
        return BAD_SCRATCH
    psi = scratch[0:o_a]
    a = scratch[o_a:o_e]
    boundedness_weights(t, times, consts, psi)
    status = parametric_solve(psi, q, fac, n, limits, x_u, tol, a, scratch[o_e:o_out],
                              scratch[o_out:o_breaks])
    if status != OK:
        return status
    return _rows_and_tables(t, state, horizon, out, a, o_breaks, o_starts, size)


# Layout of the walk's constants (one array: each array argument costs a compiled call
# about as much as a few dozen flops): the step limits (max length, min and max width), the
# last fixed foothold (x, y), the first step's window (lo, hi of its length, of its width).
LIMITS, LAST, WINDOW, N_WALK = 0, 3, 5, 9


def walk_constants(step_limits: np.ndarray, last_fixed: np.ndarray,
                   window: tuple[float, float, float, float]) -> np.ndarray:
    """The walk's constants of :func:`replan_walk` (layout above), fixed with a horizon."""
    out = np.empty(N_WALK)
    out[LIMITS:LAST], out[LAST:WINDOW], out[WINDOW:N_WALK] = step_limits, last_fixed, window
    return out


@inline_helper
def _walk_rows(horizon: tuple, walk: tuple, out: tuple) -> int:
    """The tail kept within reach, and 1 when the first step is clear (:func:`replan_walk`)."""
    nominal, frames, consts, first_row, settled = walk
    scratch, rows = out[0], out[1]
    k = horizon[0].shape[0]          # K transitions: K + 1 ZMP values in rows, psi in scratch
    if rows.shape[0] > first_row:    # (the rows of the tail: ``nominal``'s)
        prev = rows[first_row - 1] if first_row > k + 1 else consts[LAST:WINDOW]
        project_tail(prev, nominal, frames, consts[LIMITS:LAST], settled, rows[first_row:])
    along, lateral = scratch[k + 1], scratch[k + 2]     # a[:2] (:func:`scratch_layout`)
    lo_along, hi_along = consts[WINDOW], consts[WINDOW + 1]
    lo_lateral, hi_lateral = consts[WINDOW + 2], consts[WINDOW + 3]
    clear = lo_along < along < hi_along and lo_lateral < lateral < hi_lateral
    return 1 if clear else 0


def _walk_signature() -> object:
    """:func:`replan_walk`'s argument groups as numba types (None without numba)."""
    if numba is None:
        return None
    t, _, _, _, state, horizon, factor, walk, out = _types()
    return t.UniTuple(t.int64, 2)(t.float64, state, horizon, factor, walk, out)


@kernel(_walk_signature())
def replan_walk(t: float, state: tuple, horizon: tuple, factor: tuple, walk: tuple,
                out: tuple) -> tuple[int, int]:
    """:func:`replan_step`, then the tail and the first step's check (module docstring).

    Returns ``(status, clear)``: ``replan_step``'s status (the tail and check done unless it is
    NOT_MINIMISER or BAD_SCRATCH) and 1 when the first step's increment lies strictly inside
    the window (:func:`~bipedplan_ros.online.timing.timing_bounds`' test), else 0.
    """
    status = replan_step(t, state, horizon, factor, out)
    if status == NOT_MINIMISER or status == BAD_SCRATCH:
        return status, 0
    return status, _walk_rows(horizon, walk, out)


def _settle_signature() -> object:
    """:func:`replan_settle`'s argument groups as numba types (None without numba)."""
    if numba is None:
        return None
    t, v, m, c, state, horizon, _, walk, out = _types()
    problem = t.Tuple((m, v, c, m, v, v, m, t.float64, t.int64))
    return t.UniTuple(t.int64, 2)(t.float64, state, horizon, problem, walk, out, t.int64[::1])


@kernel(_settle_signature())
def replan_settle(t: float, state: tuple, horizon: tuple, problem: tuple, walk: tuple,
                  out: tuple, active: np.ndarray) -> tuple[int, int]:
    """:func:`replan_walk` where the limits ``active`` held last are not the minimiser's.

    The limits it holds found first by active-set steps from those (:func:`~.qp.settle_point`,
    written into ``active``), on the QP ``problem`` = (h, f, bmat, base, lb, ub, limits,
    tolerance, most steps); then the rows, tables, tail and check as :func:`replan_walk`. Returns
    ``(status, clear)``: the settle's status when it is not OK (NOT_BOUNDED, SINGULAR,
    NOT_MINIMISER: the rest unwritten, the exact solver decides), BAD_SCRATCH, else
    :func:`replan_step`'s.
    """
    x_u = state[2]
    times, consts = horizon[0], horizon[1]
    h, f, bmat, base, lb, ub, limits, tol, max_steps = problem
    scratch = out[0]
    n = h.shape[0]
    o_a, o_e, o_out, o_breaks, o_starts, size = scratch_layout(times.shape[0], n,
                                                               consts[D] > 0.0)
    if scratch.shape[0] != size:
        return BAD_SCRATCH, 0
    psi = scratch[0:o_a]
    a = scratch[o_a:o_e]
    boundedness_weights(t, times, consts, psi)
    status = settle_point(h, f, bmat, base, lb, ub, limits, psi, x_u, active, max_steps, tol, a,
                          scratch[o_e:o_out], scratch[o_out:o_breaks])
    if status != OK:
        return status, 0
    status = _rows_and_tables(t, state, horizon, out, a, o_breaks, o_starts, size)
    return status, _walk_rows(horizon, walk, out)


def _closest_signature() -> object:
    """:func:`replan_closest`'s argument groups as numba types (None without numba)."""
    if numba is None:
        return None
    t, v, m, c, state, horizon, _, walk, out = _types()
    i, f = t.int64, t.float64
    problem = t.Tuple((m, v, c, m, v, v, m, f, f, i, i))
    return t.UniTuple(i, 4)(f, state, horizon, problem, walk, out, v, t.int64[::1], t.boolean)


@kernel(_closest_signature())
def replan_closest(t: float, state: tuple, horizon: tuple, problem: tuple, walk: tuple,
                   out: tuple, x: np.ndarray, work: np.ndarray,
                   settle: bool) -> tuple[int, int, int, int]:
    """:func:`replan_walk` from the limits ``work`` the plan closest to bounded held last.

    On the QP ``problem`` = (h, f, bmat, base, lb, ub, limits, penalty, tolerance, most
    iterations, most settle steps), what :meth:`~bipedplan_ros.online.parametric.ParametricBoxQP.
    exact` solves then: while no plan within the limits is bounded, the plan closest to it
    (:func:`~.closest.closest_plan` from ``x``); else the minimiser, by active-set steps from
    ``work`` (:func:`~.qp.settle_point`; not when ``settle`` is false: the caller has just
    tried), or where they do not settle, by the primal active set (:func:`~.closest.active_set`)
    from the closest plan. ``x`` and ``work`` are written (the
    limits the plan holds); then the rows, tables, tail and check as :func:`replan_walk`. Returns
    ``(status, clear, feasible, iterations)``: NOT_CONVERGED where a solver did not (the rest
    unwritten: the exact solver decides), BAD_SCRATCH, else :func:`replan_step`'s status;
    ``feasible`` 1 for a bounded plan (``clear`` is 0 for the others: their timing is always
    checked).
    """
    x_u = state[2]
    times, consts = horizon[0], horizon[1]
    h, f, bmat, base, lb, ub, limits, penalty, tol, max_iter, settle_steps = problem
    scratch = out[0]
    n = h.shape[0]
    o_a, o_e, o_out, o_breaks, o_starts, size = scratch_layout(times.shape[0], n,
                                                               consts[D] > 0.0)
    if scratch.shape[0] != size:
        return BAD_SCRATCH, 0, 0, 0
    psi = scratch[0:o_a]
    boundedness_weights(t, times, consts, psi)
    e = np.empty((2, n))
    beta = np.empty(2)
    bounded = boundedness_rows(bmat, base, psi, x_u, lb, ub, e, beta)
    iterations = 1
    settled = False
    if bounded and settle:
        held = work.copy()
        if settle_point(h, f, bmat, base, lb, ub, limits, psi, x_u, held, settle_steps, tol,
                        scratch[o_a:o_e], scratch[o_e:o_out], scratch[o_out:o_breaks]) == OK:
            settled = True
            for j in range(n):
                work[j] = held[j]
                x[j] = scratch[o_a + j]
    if not settled:
        iterations = closest_plan(h, f, e, beta, penalty, lb, ub, x, work, max_iter)
        if iterations <= 0:
            return NOT_CONVERGED, 0, 0, 0
        if bounded:
            iterations = active_set(h, f, e, beta, lb, ub, x, work, max_iter)
            if iterations <= 0:
                return NOT_CONVERGED, 0, 0, 0
        r0 = -beta[0]
        r1 = -beta[1]
        for j in range(n):
            r0 += e[0, j] * x[j]
            r1 += e[1, j] * x[j]
            scratch[o_a + j] = x[j]
            scratch[o_e + j] = e[0, j]
            scratch[o_e + n + j] = e[1, j]
        scratch[o_out], scratch[o_out + 1], scratch[o_out + 2], scratch[o_out + 3] = (
            beta[0], beta[1], r0, r1)
        if bounded and not (abs(r0) <= tol and abs(r1) <= tol):
            return NOT_CONVERGED, 0, 0, 0
    r0, r1 = scratch[o_out + 2], scratch[o_out + 3]
    feasible = abs(r0) <= tol and abs(r1) <= tol
    status = _rows_and_tables(t, state, horizon, out, scratch[o_a:o_e], o_breaks, o_starts, size)
    clear = _walk_rows(horizon, walk, out)
    return status, clear if feasible else 0, 1 if feasible else 0, iterations
