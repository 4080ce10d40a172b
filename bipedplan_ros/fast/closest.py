# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""The footstep QP's exact solvers compiled: the reachable-set test and the active set.

When no step lengths within the limits make the CoM bounded (a push beyond what the
horizon can absorb, a noisy state at the edge of the support), the footstep QP's equality
is relaxed by a stiff penalty (:func:`bipedplan_ros.core.qp.solve_box_qp`):
:math:`\min \tfrac12 a^T Q a + c^T a` on the box, :math:`Q = H + P E^T E`,
:math:`c = f - P E^T \beta`, the plan closest to bounded. Consecutive states that are not
capturable are alike, so from the limits the last such solution held the primal active-set
method usually ends in an iteration or two. Where the limits do allow a bounded plan but the
steps from the last limits do not settle, that plan is the primal active set from the closest
plan (the same problem with the equality rows: its first step removes the penalty's residual).

- :func:`zonotope_interval` is :func:`~bipedplan_ros.core.qp.zonotope_scale_interval`, the
  exact test of the reachable capture points that decides between the two;
- :func:`active_set` is :func:`~bipedplan_ros.core.qp.active_set_qp`, with or without
  equality rows, each face's KKT system solved by LU with partial pivoting.

The numpy functions of :mod:`bipedplan_ros.core.qp` are the reference (the tests compare).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_helper, kernel, M, T, V
# (The reachable-set test is in .qp, whose active-set steps begin with it; here as before.)
from .qp import boundedness_equality, pivot_rows, zonotope_interval  # noqa: F401


@inline_helper
def _lu_solve(a: np.ndarray, size: int, y: np.ndarray) -> bool:
    """``y[:size]`` solving the augmented system ``a`` (size, size + 1), LU with partial pivoting.

    ``a`` is overwritten; False when a pivot vanishes.
    """
    for c in range(size):
        if not pivot_rows(a, c, size):
            return False
        for r in range(c + 1, size):
            factor = a[r, c] / a[c, c]
            if factor != 0.0:
                for j in range(c, size + 1):
                    a[r, j] -= factor * a[c, j]
    for r in range(size - 1, -1, -1):
        x = a[r, size]
        for j in range(r + 1, size):
            x -= a[r, j] * y[j]
        y[r] = x / a[r, r]
    return True


@inline_helper
def _kept_rows(e: np.ndarray, free: np.ndarray, nf: int, row: np.ndarray,
               kept: np.ndarray) -> int:
    """The equality rows that reach a free variable, in ``kept``; ``row`` their unit-norm scales.

    A row without a free variable is a zero row of the KKT system, which numpy's least squares
    (:func:`~bipedplan_ros.core.qp._newton_step`) solves with that row's multiplier 0 and the
    rest as if the row were not there: so it is left out (what the closest plan meets when it
    holds every lateral variable). Returns how many are kept.
    """
    m_kept = 0
    for i in range(e.shape[0]):
        norm = 0.0
        for r in range(nf):
            norm += e[i, free[r]] ** 2
        if norm > 0.0:
            row[m_kept] = 1.0 / max(math.sqrt(norm), 1e-300)
            kept[m_kept] = i
            m_kept += 1
    return m_kept


@inline_helper
def _newton(h: np.ndarray, f: np.ndarray, e: np.ndarray, beta: np.ndarray, x: np.ndarray,
            work: np.ndarray, free: np.ndarray, restore: bool, step: np.ndarray,
            mu: np.ndarray) -> tuple[int, bool]:
    """``step``: from ``x`` to the minimiser over the face of the bounds held in ``work``.

    And ``mu`` its equality multipliers: the KKT system of the free variables with the equality
    rows scaled to unit norm (:func:`~bipedplan_ros.core.qp._kkt_system`), its right-hand side
    ``beta - E x`` (``restore``) or 0; rows that reach no free variable left out
    (:func:`_kept_rows`). Returns (free count, regular); not regular also when fewer variables are
    free than there are rows kept (numpy's least squares decides those).
    """
    n = x.shape[0]
    nf = 0
    for j in range(n):
        step[j] = 0.0
        if work[j] == 0:
            free[nf] = j
            nf += 1
    for i in range(e.shape[0]):
        mu[i] = 0.0
    if nf == 0:
        return 0, True
    row = np.empty(e.shape[0])
    kept = np.empty(e.shape[0], np.int64)
    m = _kept_rows(e, free, nf, row, kept)
    if nf < m:
        return nf, False
    size = nf + m
    a = np.zeros((size, size + 1))
    for r in range(nf):
        j = free[r]
        for c in range(nf):
            a[r, c] = h[j, free[c]]
        g = f[j]
        for k in range(n):
            g += h[j, k] * x[k]
        a[r, size] = -g
        for i in range(m):
            a[r, nf + i] = row[i] * e[kept[i], j]
            a[nf + i, r] = row[i] * e[kept[i], j]
    for i in range(m):
        rest = 0.0
        if restore:
            rest = beta[kept[i]]
            for k in range(n):
                rest -= e[kept[i], k] * x[k]
        a[nf + i, size] = row[i] * rest
    y = np.empty(size)
    if not _lu_solve(a, size, y):
        return nf, False
    for r in range(nf):
        step[free[r]] = y[r]
    for i in range(m):
        mu[kept[i]] = y[nf + i] * row[i]
    return nf, True


@inline_helper
def _negligible(step: np.ndarray, x: np.ndarray) -> bool:
    """The step is below 1e-9 of the iterate's scale."""
    big_step = 0.0
    big_x = 0.0
    for j in range(x.shape[0]):
        big_step = max(big_step, abs(step[j]))
        big_x = max(big_x, abs(x[j]))
    return big_step <= 1e-9 * (1.0 + big_x)


@inline_helper
def _release_for_rows(e: np.ndarray, beta: np.ndarray, lb: np.ndarray, ub: np.ndarray,
                      x: np.ndarray, work: np.ndarray) -> bool:
    """Free a held variable for every equality row that is missed and reaches no free variable.

    No step on that face could restore such a row (the closest plan holding every lateral
    variable misses the lateral row by the penalty's residual): the held variable that moves it
    towards ``beta`` off its bound with the most reach, ``|e_ij| (u_j - l_j)``, is freed. False
    when a missed row has none (then numpy's solver decides).
    """
    n = x.shape[0]
    for i in range(e.shape[0]):
        reaches = False
        rest = beta[i]
        for j in range(n):
            rest -= e[i, j] * x[j]
            if work[j] == 0 and e[i, j] != 0.0:
                reaches = True
        if reaches or abs(rest) <= 1e-12 * (1.0 + abs(beta[i])):
            continue
        best = -1
        reach = 0.0
        for j in range(n):
            if work[j] != 0 and lb[j] < ub[j] and work[j] * e[i, j] * rest > 0.0:
                if abs(e[i, j]) * (ub[j] - lb[j]) > reach:
                    best, reach = j, abs(e[i, j]) * (ub[j] - lb[j])
        if best < 0:
            return False
        work[best] = 0
    return True


@inline_helper
def _blocking(x: np.ndarray, step: np.ndarray, free: np.ndarray, nf: int, lb: np.ndarray,
              ub: np.ndarray) -> tuple[int, float, int]:
    """The first bound the full ``step`` crosses: (index, fraction, side); index -1: none."""
    blocking = -1
    length = math.inf
    side = 0
    for r in range(nf):
        j = free[r]
        target = x[j] + step[j]
        if target < lb[j]:
            ratio, s = (lb[j] - x[j]) / step[j], 1
        elif target > ub[j]:
            ratio, s = (ub[j] - x[j]) / step[j], -1
        else:
            continue
        if ratio < length:
            length, blocking, side = ratio, j, s
    return blocking, length, side


@inline_helper
def _worst_held(h: np.ndarray, f: np.ndarray, e: np.ndarray, mu: np.ndarray, lb: np.ndarray,
                ub: np.ndarray, x: np.ndarray, work: np.ndarray) -> int:
    """The held bound whose multiplier is the most wrong, -1 when every one is right (1e-12)."""
    n = x.shape[0]
    worst = 0
    worst_value = -math.inf
    big_lag = 0.0
    for j in range(n):
        lag = f[j]
        for k in range(n):
            lag += h[j, k] * x[k]
        for i in range(e.shape[0]):
            lag += e[i, j] * mu[i]
        big_lag = max(big_lag, abs(lag))
        wrong = 0.0
        if lb[j] != ub[j]:
            if work[j] > 0:
                wrong = -lag
            elif work[j] < 0:
                wrong = lag
        if wrong > worst_value:
            worst_value, worst = wrong, j
    return -1 if worst_value <= 1e-12 * (1.0 + big_lag) else worst


@kernel(f'int64({M}, {V}, {M}, {V}, {V}, {V}, {V}, int64[::1], int64)')
def active_set(h: np.ndarray, f: np.ndarray, e: np.ndarray, beta: np.ndarray, lb: np.ndarray,
               ub: np.ndarray, x: np.ndarray, work: np.ndarray, max_iter: int) -> int:
    r"""Primal active set on :math:`\min \tfrac12 x^T H x + f^T x`, :math:`E x = \beta`, bounds.

    :func:`~bipedplan_ros.core.qp.active_set_qp` step for step (``e`` may have no rows), from
    ``x`` (within the bounds, on the equality up to small errors) with the bounds held in
    ``work`` (+1 lower, -1 upper, 0 free), both updated in place. A row that reaches no free
    variable is left out of the face, as numpy's least squares leaves it (:func:`_kept_rows`);
    if it is missed, a held variable is freed first (:func:`_release_for_rows`). Returns the
    iterations when it converged with a trustworthy face (the Newton step within the face at the
    minimiser negligible), minus them when it did not, 0 when a face's KKT matrix is singular or
    has fewer free variables than rows that reach them (then numpy's solver decides).
    """
    n = x.shape[0]
    for j in range(n):
        if work[j] > 0:
            x[j] = lb[j]
        elif work[j] < 0:
            x[j] = ub[j]
    free = np.empty(n, np.int64)
    step = np.empty(n)
    mu = np.empty(e.shape[0])
    for it in range(1, max_iter + 1):
        if not _release_for_rows(e, beta, lb, ub, x, work):
            return 0
        nf, regular = _newton(h, f, e, beta, x, work, free, True, step, mu)
        if not regular:
            return 0
        tiny = _negligible(step, x)
        if not tiny:
            blocking, length, side = _blocking(x, step, free, nf, lb, ub)
            if blocking >= 0:
                for j in range(n):
                    x[j] = min(max(x[j] + length * step[j], lb[j]), ub[j])
                x[blocking] = lb[blocking] if side > 0 else ub[blocking]
                work[blocking] = side
                continue
        for j in range(n):
            x[j] = min(max(x[j] + step[j], lb[j]), ub[j]) if tiny else x[j] + step[j]
        worst = _worst_held(h, f, e, mu, lb, ub, x, work)
        if worst < 0:
            _, regular = _newton(h, f, e, beta, x, work, free, False, step, mu)
            return it if regular and _negligible(step, x) else -it
        work[worst] = 0
    return -max_iter


@kernel(f'boolean({T}, {M}, {V}, {V}, {V}, {V}, {M}, {V})')
def boundedness_rows(bmat: np.ndarray, base: np.ndarray, psi: np.ndarray, x_u: np.ndarray,
                     lb: np.ndarray, ub: np.ndarray, e: np.ndarray, beta: np.ndarray) -> bool:
    r"""The boundedness equality :math:`E a = \beta` of weights ``psi``, and whether it can hold.

    ``e`` (2, n) and ``beta`` (2,) are written (:math:`E = \sum_k \psi_k B_k`,
    :math:`\beta = x_u - \sum_k \psi_k base_k`); returns whether some point within the bounds
    meets it (:func:`zonotope_interval`).
    """
    boundedness_equality(bmat, base, psi, x_u, e, beta)
    lo, hi = zonotope_interval(e, lb, ub, beta, np.zeros(2))
    return lo <= 1.0 <= hi


@kernel(f'int64({M}, {V}, {M}, {V}, float64, {V}, {V}, {V}, int64[::1], int64)')
def closest_plan(h: np.ndarray, f: np.ndarray, e: np.ndarray, beta: np.ndarray, penalty: float,
                 lb: np.ndarray, ub: np.ndarray, x: np.ndarray, work: np.ndarray,
                 max_iter: int) -> int:
    r"""The plan closest to bounded: :func:`active_set` on the penalised QP, from ``x``, ``work``.

    :math:`Q = H + P E^T E`, :math:`c = f - P E^T \beta` (``penalty`` P), as
    :func:`~bipedplan_ros.core.qp.solve_box_qp` relaxes the equality; ``x`` and ``work`` updated
    in place; returns what :func:`active_set` returns.
    """
    n = h.shape[0]
    q = np.empty((n, n))
    c = np.empty(n)
    for i in range(n):
        c[i] = f[i] - penalty * (e[0, i] * beta[0] + e[1, i] * beta[1])
        for j in range(n):
            q[i, j] = h[i, j] + penalty * (e[0, i] * e[0, j] + e[1, i] * e[1, j])
    return active_set(q, c, np.zeros((0, n)), np.zeros(0), lb, ub, x, work, max_iter)
