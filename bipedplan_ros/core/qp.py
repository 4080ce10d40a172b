# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Convex quadratic programs with linear equalities and bounds, solved exactly.

.. math::

    \min_x \tfrac12 x^T H x + f^T x \quad \text{s.t.}\quad E x = \beta,
    \quad l \le x \le u

with :math:`H` positive definite. :func:`active_set_qp` is the one primal active-set method
of the package (Nocedal & Wright, Algorithm 16.3): the bounded design of
:mod:`bipedplan_ros.core.design` (:math:`C\alpha = b`, bounds possibly infinite) and the
footstep-adaptation QP of the planner both use it, from a feasible start that
:func:`feasible_point` takes from an LP vertex.

:func:`solve_box_qp` is the footstep QP: ``E a = beta`` is the boundedness constraint (4)
in x and y (two rows), ``a`` the free step increments in their step frames (and ZMP
offsets), ``l, u`` the step-length and step-width limits. Whether the limits allow the
equality at all is decided exactly on the 2-D zonotope ``{E a : l <= a <= u}`` of reachable
capture points (:func:`zonotope_scale_interval`). If they do, the problem is solved
exactly: primal-dual active-set steps warm-started from the previous replan's limits and,
should they not settle, the primal active set from an LP vertex. If they do not, the
equality is relaxed by a stiff penalty and the box problem solved by the same primal active
set: the minimiser is the plan whose capture point comes closest to bounded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
# Imported with the module rather than inside a replan: scipy.optimize is slow to import.
from scipy.optimize import linprog

PENALTY = 1e8           # weight of the relaxed boundedness residual [1/m^2]
FEASIBILITY_TOL = 1e-9  # [m] boundedness residual accepted as exact


@dataclass
class BoxQPResult:
    """Solution of :func:`solve_box_qp`."""

    a: np.ndarray           # minimiser (exact when ``feasible``)
    residual: np.ndarray    # E a - beta [m]
    feasible: bool          # the equality holds within FEASIBILITY_TOL
    active: np.ndarray      # limits held: +1 lower, -1 upper, 0 free
    iterations: int


@dataclass(frozen=True)
class ActiveSetResult:
    """Outcome of :func:`active_set_qp`."""

    x: np.ndarray       # the last iterate: the minimiser when ``converged``
    active: np.ndarray  # bounds held: +1 lower, -1 upper, 0 free (int)
    iterations: int
    converged: bool     # the KKT conditions hold at ``x``


def _kkt_system(h: np.ndarray, e: np.ndarray, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """KKT matrix of the free variables and the row scales of the equality.

    The equality rows enter scaled to unit norm (the footstep QP's far future steps have
    coefficients near 1e-6); the multipliers are the solution's entries times the scales.
    """
    nf, m = int(free.sum()), e.shape[0]
    e_f = e[:, free]
    row = 1.0 / np.maximum(np.linalg.norm(e_f, axis=1), 1e-300)
    kkt = np.zeros((nf + m, nf + m))
    kkt[:nf, :nf] = h[np.ix_(free, free)]
    kkt[:nf, nf:] = (row[:, None] * e_f).T
    kkt[nf:, :nf] = row[:, None] * e_f
    return kkt, row


def _kkt_solve(h: np.ndarray, e: np.ndarray, free: np.ndarray, top: np.ndarray,
               bottom: np.ndarray, least_squares: bool = False
               ) -> tuple[np.ndarray, np.ndarray]:
    r"""Solve :math:`H_{FF} y + E_F^T \mu = top,\ E_F y = bottom` for the free variables.

    Returns ``(y, mu)``; raises ``LinAlgError`` on a singular KKT matrix unless
    ``least_squares`` (then the least-squares solution).
    """
    nf = int(free.sum())
    kkt, row = _kkt_system(h, e, free)
    rhs = np.concatenate([top, row * bottom])
    if least_squares:
        sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
    else:
        sol = np.linalg.solve(kkt, rhs)
    return sol[:nf], sol[nf:] * row


def _face_minimiser(h: np.ndarray, f: np.ndarray, e: np.ndarray, beta: np.ndarray,
                    x: np.ndarray, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimiser with ``E x = beta`` and the variables outside ``free`` held at ``x``.

    Also its equality multipliers; ``LinAlgError`` on a singular KKT matrix.
    """
    held = ~free
    y, mu = _kkt_solve(h, e, free, -(f[free] + h[np.ix_(free, held)] @ x[held]),
                       beta - e[:, held] @ x[held])
    out = x.copy()
    out[free] = y
    return out, mu


def _newton_step(h: np.ndarray, f: np.ndarray, e: np.ndarray, beta: np.ndarray,
                 x: np.ndarray, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Step from ``x`` to the minimiser over the face of the bounds held outside ``free``.

    Also the equality multipliers there.

    Solving for the step rather than the point keeps the equality as exact as it already
    is: the KKT system's rounding scales with the step, which vanishes near the optimum.
    """
    step = np.zeros_like(x)
    least_squares = bool(e.shape[0]) and int(free.sum()) < e.shape[0]
    args = (h, e, free, -(h @ x + f)[free], beta - e @ x)
    try:
        step[free], mu = _kkt_solve(*args, least_squares=least_squares)
    except np.linalg.LinAlgError:
        step[free], mu = _kkt_solve(*args, least_squares=True)
    return step, mu


def feasible_point(e: np.ndarray, beta: np.ndarray, lb: np.ndarray,
                   ub: np.ndarray) -> np.ndarray | None:
    """A vertex of ``{x : E x = beta, lb <= x <= ub}`` from an LP (HiGHS), or None if empty.

    Infinite bounds are allowed. The vertex is clipped into the bounds; it meets the
    equality to the LP's tolerance (:func:`active_set_qp` restores it exactly).
    """
    bounds = [(a if np.isfinite(a) else None, z if np.isfinite(z) else None)
              for a, z in zip(lb, ub)]
    lp = linprog(np.zeros(lb.size), A_eq=e, b_eq=beta, bounds=bounds, method='highs')
    if lp.status != 0 or lp.x is None:
        return None
    return np.clip(lp.x, lb, ub)


def _ratio_test(x: np.ndarray, step: np.ndarray, free: np.ndarray, lb: np.ndarray,
                ub: np.ndarray) -> tuple[int, float, int] | None:
    """The first bound the full ``step`` from ``x`` crosses: (index, fraction, side)."""
    target = x + step
    low = free & (target < lb)          # (never for an infinite bound)
    high = free & (target > ub)
    if not (low.any() or high.any()):
        return None
    ratios = np.full(x.size, np.inf)
    ratios[low] = (lb[low] - x[low]) / step[low]
    ratios[high] = (ub[high] - x[high]) / step[high]
    j = int(np.argmin(ratios))
    return j, float(ratios[j]), 1 if low[j] else -1


def _settled(h: np.ndarray, f: np.ndarray, e: np.ndarray, x: np.ndarray,
             free: np.ndarray) -> bool:
    """Whether the KKT system of the face is trustworthy at its minimiser ``x``.

    A Newton step within the face (:math:`E_F p = 0`) from the minimiser is zero in exact
    arithmetic; when the computed one is not negligible, the system has lost the digits
    that make ``x`` exact (a capture point at the very edge of the reachable set, held by a
    nearly dependent pair of far-future variables), and ``x`` is not reported as converged.
    """
    if not free.any():
        return True
    try:
        step, _ = _kkt_solve(h, e, free, -(h @ x + f)[free], np.zeros(e.shape[0]))
    except np.linalg.LinAlgError:
        return False
    return bool(np.abs(step).max() <= 1e-9 * (1.0 + np.abs(x).max()))


def active_set_qp(h: np.ndarray, f: np.ndarray, e: np.ndarray, beta: np.ndarray,
                  lb: np.ndarray, ub: np.ndarray, x: np.ndarray,
                  work: np.ndarray | None = None, max_iter: int = 60) -> ActiveSetResult:
    r"""Primal active-set method for the equality- and bound-constrained QP.

    Each iteration minimises over the face of the bounds in the working set; a bound met on
    the way to that minimiser joins the working set, and at the minimiser the held bound
    with the most negative multiplier :math:`\nu` of

    .. math:: H x + f + E^T \mu = \sum_{j\ \text{held}} \nu_j s_j e_j, \quad
              s_j = +1 \text{ (lower)}, -1 \text{ (upper)}

    leaves it, until every :math:`\nu_j \ge 0` (a bound with ``lb == ub`` never leaves).

    Args:
        h: Hessian (n, n), positive definite.
        f: Linear term (n,).
        e: Equality rows (m, n), linearly independent; m may be 0.
        beta: Equality right-hand side (m,).
        lb: Lower bounds (n,), ``lb <= ub``, -inf where there is none.
        ub: Upper bounds (n,), +inf where there is none.
        x: Start within the bounds, on the equality up to small errors (which the first
            full step removes).
        work: Bounds held at the start (+1 lower, -1 upper, 0 free), together with the
            equality rows linearly independent; default none.
        max_iter: Iterations before giving up (``converged`` False).
    """
    n = x.size
    work = np.zeros(n, dtype=int) if work is None else np.array(work, dtype=int)
    x = np.where(work > 0, lb, np.where(work < 0, ub, x))
    fixed = lb == ub
    it = 0
    for it in range(1, max_iter + 1):
        free = work == 0
        if free.any():
            step, mu = _newton_step(h, f, e, beta, x, free)
        else:
            step, mu = np.zeros_like(x), np.zeros(0)
        # A step at rounding level only restores the equality: taking it whole (clipped)
        # keeps a degenerate vertex from collecting bounds that depend on the equality rows.
        tiny = np.abs(step).max(initial=0.0) <= 1e-9 * (1.0 + np.abs(x).max())
        block = None if tiny else _ratio_test(x, step, free, lb, ub)
        if block is not None:
            j, length, side = block
            x = np.clip(x + length * step, lb, ub)
            x[j] = lb[j] if side > 0 else ub[j]
            work[j] = side
            continue
        x = np.clip(x + step, lb, ub) if tiny else x + step
        lag = h @ x + f
        if mu.size:
            lag = lag + e.T @ mu
        wrong = (np.where((work > 0) & ~fixed, -lag, 0.0)
                 + np.where((work < 0) & ~fixed, lag, 0.0))
        j = int(np.argmax(wrong))
        if wrong[j] <= 1e-12 * (1.0 + np.abs(lag).max()):
            return ActiveSetResult(x, work, it, _settled(h, f, e, x, work == 0))
        work[j] = 0
    return ActiveSetResult(x, work, it, False)


def _held(at_lb: np.ndarray, at_ub: np.ndarray) -> np.ndarray:
    """The working set as ints: +1 held at the lower bound, -1 at the upper, 0 free."""
    return np.where(at_lb, 1, np.where(at_ub, -1, 0))


def _polish(h: np.ndarray, f: np.ndarray, e: np.ndarray, beta: np.ndarray, lb: np.ndarray,
            ub: np.ndarray, x: np.ndarray, at_lb: np.ndarray, at_ub: np.ndarray,
            max_iter: int = 12) -> tuple[np.ndarray, np.ndarray, int] | None:
    """Primal-dual active-set updates from the limits ``at_lb``, ``at_ub`` (a warm start).

    Solve the KKT system with those limits held and ``E a = beta`` exactly; put violated
    limits into the held set and release limits whose multiplier has the wrong sign, until
    the KKT conditions hold. Unlike :func:`active_set_qp` it needs no feasible start, and
    from the previous replan's limits it usually settles at once. Returns
    ``(a, held, iterations)``, or None if it does not settle.
    """
    m = e.shape[0]
    scale = 1.0 + np.abs(lb).max() + np.abs(ub).max()
    for it in range(1, max_iter + 1):
        free = ~(at_lb | at_ub)
        if int(free.sum()) < m:
            return None
        held = np.where(at_lb, lb, np.where(at_ub, ub, x))
        try:
            cand, mu = _face_minimiser(h, f, e, beta, held, free)
        except np.linalg.LinAlgError:
            return None
        if not (np.all(np.isfinite(cand)) and np.all(np.isfinite(mu))):
            return None
        grad = h @ cand + f + e.T @ mu
        tol = 1e-10 * scale
        over_lb = free & (cand < lb - tol)
        over_ub = free & (cand > ub + tol)
        gtol = 1e-9 * (1.0 + np.abs(grad).max())
        wrong_lb = at_lb & (grad < -gtol)
        wrong_ub = at_ub & (grad > gtol)
        if not (over_lb.any() or over_ub.any() or wrong_lb.any() or wrong_ub.any()):
            if np.abs(e @ cand - beta).max() > FEASIBILITY_TOL:
                return None
            return np.clip(cand, lb, ub), _held(at_lb, at_ub), it
        at_lb = (at_lb & ~wrong_lb) | over_lb
        at_ub = (at_ub & ~wrong_ub) | over_ub
    return None


def _exact_solution(h: np.ndarray, f: np.ndarray, e: np.ndarray, beta: np.ndarray,
                    lb: np.ndarray, ub: np.ndarray, start: np.ndarray | None,
                    warm: np.ndarray | None) -> BoxQPResult | None:
    """The footstep QP with the equality exact.

    :func:`_polish` from ``warm`` (or from the clipped unconstrained minimiser), then
    :func:`active_set_qp` from an LP vertex.
    """
    if warm is not None and warm.shape == lb.shape:
        guess = np.where(warm > 0, lb, np.where(warm < 0, ub, 0.5 * (lb + ub)))
        at_lb0, at_ub0 = warm > 0, warm < 0
    else:
        x0 = np.linalg.solve(h, -f) if start is None else np.asarray(start, dtype=float)
        guess = np.clip(x0, lb, ub)
        at_lb0, at_ub0 = guess <= lb, (guess >= ub) & ~(guess <= lb)
    exact = _polish(h, f, e, beta, lb, ub, guess, at_lb0, at_ub0)
    if exact is None:
        vertex = feasible_point(e, beta, lb, ub)
        if vertex is None:
            return None
        sol = active_set_qp(h, f, e, beta, lb, ub, vertex)
        if not sol.converged or np.abs(e @ sol.x - beta).max() > FEASIBILITY_TOL:
            return None
        exact = sol.x, sol.active, sol.iterations
    a, held, iterations = exact
    return BoxQPResult(a, e @ a - beta, True, held, iterations)


def solve_box_qp(h: np.ndarray, f: np.ndarray, e: np.ndarray, beta: np.ndarray,
                 lb: np.ndarray, ub: np.ndarray, start: np.ndarray | None = None,
                 warm: np.ndarray | None = None,
                 warm_closest: np.ndarray | None = None) -> BoxQPResult:
    """Solve the footstep-adaptation QP exactly (see the module docstring).

    Args:
        h: Cost Hessian, shape (n, n), positive definite.
        f: Cost gradient at zero, shape (n,).
        e: Equality matrix, shape (m, n).
        beta: Equality right-hand side, shape (m,).
        lb: Lower bounds, shape (n,), ``lb <= ub``.
        ub: Upper bounds, shape (n,).
        start: Initial guess for the relaxed problem (clipped into the box).
        warm: Limits active in a previous, similar solution (int array: +1 lower, -1 upper,
            0 free), the usual case at the next replan.
        warm_closest: The same for the plan closest to bounded, when there is none that is
            bounded (the limits the last such solution held: consecutive states that are not
            capturable are alike too).
    """
    feasible_set = True
    if e.shape[0] == 2:
        lo, hi = zonotope_scale_interval(e, lb, ub, beta, np.zeros(2))
        feasible_set = lo <= 1.0 <= hi
    if feasible_set:
        exact = _exact_solution(h, f, e, beta, lb, ub, start, warm)
        if exact is not None:
            return exact
    # No limits-respecting increments make the CoM bounded (or the exact methods failed):
    # the penalised minimiser is the plan whose capture point comes closest to bounded.
    q = h + PENALTY * (e.T @ e)
    c = f - PENALTY * (e.T @ beta)
    x0 = np.linalg.solve(h, -f) if start is None else np.asarray(start, dtype=float)
    x0 = np.clip(x0, lb, ub)
    held = (_held(x0 <= lb, x0 >= ub) if warm_closest is None
            or warm_closest.shape != x0.shape else warm_closest)
    sol = active_set_qp(q, c, np.zeros((0, x0.size)), np.zeros(0), lb, ub, x0, held)
    residual = e @ sol.x - beta
    return BoxQPResult(sol.x, residual, bool(np.abs(residual).max() <= FEASIBILITY_TOL),
                       sol.active, sol.iterations)


def zonotope_scale_interval(e: np.ndarray, lb: np.ndarray, ub: np.ndarray, q: np.ndarray,
                            offset: np.ndarray) -> tuple[float, float]:
    """Interval of ``s`` for which ``s q - offset`` lies in ``{E a : l <= a <= u}`` (2-D).

    The set is a zonotope with centre ``E (l+u)/2`` and generators ``E_i (u_i - l_i)/2``;
    membership is checked exactly along every generator and its normal. Returns
    ``(lo, hi)``, empty when ``lo > hi``.
    """
    centre = e @ (0.5 * (lb + ub))
    gens = e * (0.5 * (ub - lb))                # columns are generators
    normals = np.hstack([gens, np.vstack([-gens[1], gens[0]])])
    keep = np.abs(normals).sum(axis=0) > 0.0
    normals = normals[:, keep]
    if normals.shape[1] == 0:
        normals = np.eye(2)
    radius = np.abs(normals.T @ gens).sum(axis=1)
    slope = normals.T @ q                       # n . (s q - offset - centre) = s*slope - icpt
    icpt = normals.T @ (offset + centre)
    tol = 1e-12 * (1.0 + radius)
    flat = np.abs(slope) < 1e-15
    if np.any(flat & (np.abs(icpt) > radius + tol)):
        return 1.0, 0.0
    sl, ic, rt = slope[~flat], icpt[~flat], (radius + tol)[~flat]
    if sl.size == 0:
        return -np.inf, np.inf
    a, b = (ic - rt) / sl, (ic + rt) / sl       # -r <= s*sl - ic <= r
    return float(np.minimum(a, b).max()), float(np.maximum(a, b).min())
