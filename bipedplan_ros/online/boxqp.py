# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The footstep-adaptation problem: a small quadratic program solved exactly.

.. math::

    \\min_a \\tfrac12 a^T H a + f^T a \\quad \\text{s.t.}\\quad E a = \\beta,
    \\quad l \\le a \\le u

``E a = beta`` is the boundedness constraint (4) in x and y (two rows); ``a`` are the free
step increments in their step frames (and ZMP offsets), ``l, u`` the step-length and
step-width limits. Whether the limits allow the equality at all is decided exactly on the
2-D zonotope ``{E a : l <= a <= u}`` of reachable capture points. If they do, the problem is
solved exactly: primal-dual active-set steps warm-started from the previous replan's limits,
and, should they not settle, Nocedal & Wright's primal active set from an LP vertex. If they
do not, the equality is relaxed by a stiff penalty and the box problem solved by a primal
active set: the minimiser is the plan whose capture point comes closest to bounded.

:class:`ParametricBoxQP` holds one horizon's problem between touchdowns, where only the
weights of the equality change, and re-solves it from the held limits of the previous
solution with a 2x2 system (verified against the KKT conditions; else the above).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog  # imported up front: the first import takes ~1 s

from ..fast import kernels

PENALTY = 1e8       # weight of the relaxed boundedness residual [1/m^2]
FEASIBILITY_TOL = 1e-9  # [m] boundedness residual accepted as exact


@dataclass
class BoxQPResult:
    """Solution of :func:`solve_box_qp`."""

    a: np.ndarray           # minimiser (exact when ``feasible``)
    residual: np.ndarray    # E a - beta [m]
    feasible: bool          # the equality holds within FEASIBILITY_TOL
    active: np.ndarray      # limits held: +1 lower, -1 upper, 0 free (bool when relaxed)
    iterations: int


def _box_active_set(q: np.ndarray, c: np.ndarray, lb: np.ndarray, ub: np.ndarray,
                    x: np.ndarray, max_iter: int = 60) -> tuple[np.ndarray, np.ndarray, int]:
    """Primal active-set method for min 1/2 x^T Q x + c^T x on a box, from a feasible x."""
    n = x.size
    at_lb = x <= lb
    at_ub = x >= ub
    it = 0
    for it in range(1, max_iter + 1):
        work = at_lb | at_ub
        free = ~work
        # Newton step on the free variables with the working set held.
        x_new = x.copy()
        if free.any():
            rhs = -(c[free] + q[np.ix_(free, work)] @ x[work])
            x_new[free] = np.linalg.solve(q[np.ix_(free, free)], rhs)
        step = x_new - x
        lo_hit = free & (x_new < lb)
        up_hit = free & (x_new > ub)
        if lo_hit.any() or up_hit.any():
            ratios = np.full(n, np.inf)
            ratios[lo_hit] = (lb[lo_hit] - x[lo_hit]) / step[lo_hit]
            ratios[up_hit] = (ub[up_hit] - x[up_hit]) / step[up_hit]
            j = int(np.argmin(ratios))
            x = np.clip(x + ratios[j] * step, lb, ub)
            if lo_hit[j]:
                x[j] = lb[j]
                at_lb[j] = True
            else:
                x[j] = ub[j]
                at_ub[j] = True
            continue
        x = x_new
        grad = q @ x + c
        # Multipliers of the held bounds: release the most violated one, if any.
        wrong = np.where(at_lb, -grad, 0.0) + np.where(at_ub, grad, 0.0)
        j = int(np.argmax(wrong))
        if wrong[j] <= 1e-12 * (1.0 + np.abs(grad).max()):
            return x, np.where(at_lb, 1, np.where(at_ub, -1, 0)), it
        at_lb[j] = False
        at_ub[j] = False
    return x, np.where(at_lb, 1, np.where(at_ub, -1, 0)), it


def solve_box_qp(h: np.ndarray, f: np.ndarray, e: np.ndarray, beta: np.ndarray,
                 lb: np.ndarray, ub: np.ndarray, start: np.ndarray | None = None,
                 warm: np.ndarray | None = None) -> BoxQPResult:
    """Solve the footstep-adaptation QP exactly (see module docstring).

    Args:
        h: Cost Hessian, shape (n, n), positive definite.
        f: Cost gradient at zero, shape (n,).
        e: Equality matrix, shape (m, n).
        beta: Equality right-hand side, shape (m,).
        lb, ub: Bounds, shape (n,), ``lb <= ub``.
        start: Initial guess for the relaxed problem (clipped into the box).
        warm: Limits active in a previous, similar solution (int array: +1 lower, -1 upper,
            0 free), the usual case when replanning a few milliseconds later.
    """
    feasible_set = True
    if e.shape[0] == 2:
        lo, hi = zonotope_scale_interval(e, lb, ub, beta, np.zeros(2))
        feasible_set = lo <= 1.0 <= hi
    if feasible_set:
        # Exact equality from the start: primal-dual active set (warm), then a primal
        # active set from an LP vertex if that does not settle.
        if warm is not None and warm.shape == lb.shape:
            guess = np.where(warm > 0, lb, np.where(warm < 0, ub, 0.5 * (lb + ub)))
            at_lb0, at_ub0 = warm > 0, warm < 0
        else:
            x0 = np.linalg.solve(h, -f) if start is None else np.asarray(start, dtype=float)
            guess = np.clip(x0, lb, ub)
            at_lb0, at_ub0 = guess <= lb, (guess >= ub) & ~(guess <= lb)
        exact = _polish(h, f, e, beta, lb, ub, guess, at_lb0, at_ub0)
        if exact is None:
            exact = _primal_active_set(h, f, e, beta, lb, ub)
        if exact is not None:
            a, act, iters = exact
            return BoxQPResult(a, e @ a - beta, True, act, iters)
    # No limits-respecting increments make the CoM bounded (or the exact methods failed):
    # the penalised minimiser is the plan whose capture point comes closest to bounded.
    q = h + PENALTY * (e.T @ e)
    c = f - PENALTY * (e.T @ beta)
    x0 = np.linalg.solve(h, -f) if start is None else np.asarray(start, dtype=float)
    x, active, iters = _box_active_set(q, c, lb, ub, np.clip(x0, lb, ub))
    residual = e @ x - beta
    return BoxQPResult(x, residual, bool(np.abs(residual).max() <= FEASIBILITY_TOL), active,
                       iters)


def _kkt_system(h: np.ndarray, e: np.ndarray, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """KKT matrix of the free variables with the equality rows scaled to unit norm (far
    future steps have 1e-6 coefficients), and the row scales (multipliers = sol * row)."""
    nf, m = int(free.sum()), e.shape[0]
    e_f = e[:, free]
    row = 1.0 / np.maximum(np.linalg.norm(e_f, axis=1), 1e-300)
    kkt = np.zeros((nf + m, nf + m))
    kkt[:nf, :nf] = h[np.ix_(free, free)]
    kkt[:nf, nf:] = (row[:, None] * e_f).T
    kkt[nf:, :nf] = row[:, None] * e_f
    return kkt, row


def _primal_active_set(h, f, e, beta, lb, ub, max_iter: int = 60):
    """Nocedal & Wright's Algorithm 16.3 for the box QP with ``E a = beta``.

    The feasible start is a vertex from an LP (HiGHS); returns None when the equality
    cannot hold within the limits.
    """
    n, m = h.shape[0], e.shape[0]
    lp = linprog(np.zeros(n), A_eq=e, b_eq=beta, bounds=list(zip(lb, ub)), method='highs')
    if lp.status != 0:
        return None
    x = np.clip(lp.x, lb, ub)
    # Working set: bounds held (+1 lower, -1 upper, 0 not held).
    work = np.zeros(n, dtype=int)
    for it in range(1, max_iter + 1):
        free = work == 0
        nf = int(free.sum())
        g = h @ x + f
        kkt, row = _kkt_system(h, e, free)
        rhs = np.concatenate([-g[free], np.zeros(m)])
        try:
            sol = np.linalg.solve(kkt, rhs)
        except np.linalg.LinAlgError:
            sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
        step = np.zeros(n)
        step[free] = sol[:nf]
        if np.abs(step).max() <= 1e-9 * (1.0 + np.abs(x).max()):
            mu = sol[nf:] * row
            lag = g + e.T @ mu
            nu = np.where(work == 1, lag, np.where(work == -1, -lag, np.inf))
            j = int(np.argmin(nu))
            if nu[j] >= -1e-12 * (1.0 + np.abs(lag).max()):
                if np.abs(e @ x - beta).max() > FEASIBILITY_TOL:
                    return None
                return x, work.copy(), it
            work[j] = 0
            continue
        ratios = np.full(n, np.inf)
        down = free & (step < 0.0)
        up = free & (step > 0.0)
        ratios[down] = (lb[down] - x[down]) / step[down]
        ratios[up] = (ub[up] - x[up]) / step[up]
        j = int(np.argmin(ratios))
        alpha = min(1.0, max(ratios[j], 0.0))
        x = np.clip(x + alpha * step, lb, ub)
        if alpha < 1.0:
            work[j] = 1 if step[j] < 0.0 else -1
            x[j] = lb[j] if step[j] < 0.0 else ub[j]
    return None


def _polish(h, f, e, beta, lb, ub, x, at_lb=None, at_ub=None, max_iter: int = 12):
    """Exact equality on top of the penalised solution: primal-dual active-set updates.

    Starting from the limits active at ``x``, solve the KKT system with ``E a = beta``
    exactly; put violated limits into the active set and release limits whose multiplier
    has the wrong sign, until the KKT conditions hold. Returns None if it does not settle.
    """
    m = e.shape[0]
    scale = 1.0 + np.abs(lb).max() + np.abs(ub).max()
    if at_lb is None:
        at_lb = x <= lb
        at_ub = (x >= ub) & ~at_lb
    for it in range(1, max_iter + 1):
        active = at_lb | at_ub
        free = ~active
        nf = int(free.sum())
        if nf < m:
            return None
        xa = np.where(at_lb, lb, ub)[active]
        kkt, row = _kkt_system(h, e, free)
        rhs = np.concatenate([-(f[free] + h[np.ix_(free, active)] @ xa),
                              row * (beta - e[:, active] @ xa)])
        try:
            sol = np.linalg.solve(kkt, rhs)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(sol)):
            return None
        cand = np.empty_like(x)
        cand[active] = xa
        cand[free] = sol[:nf]
        mu = sol[nf:] * row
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
            return np.clip(cand, lb, ub), np.where(at_lb, 1, np.where(at_ub, -1, 0)), it
        at_lb = (at_lb & ~wrong_lb) | over_lb
        at_ub = (at_ub & ~wrong_ub) | over_ub
    return None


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


class ParametricBoxQP:
    """The footstep QP of one horizon, re-solved for every measured state.

    Between two touchdowns the planner's QP keeps its cost, its limits and the affine map
    from the variables to the ZMP targets, ``v_k = base_k + B_k a``; only the weights of the
    boundedness row change with time and state:

    .. math:: E(\\psi) = \\sum_k \\psi_k B_k, \\qquad
              \\beta(\\psi, x_u) = x_u - \\sum_k \\psi_k\\, base_k .

    With the limits held as in the previous solution (the usual case a few milliseconds
    later) the minimiser is affine in the two equality multipliers ``lam``:
    ``a = a_0 + (E_F M)^T lam`` with ``M = H_FF^{-1}`` and ``a_0`` the cost minimiser for
    those limits, ``lam`` solving the 2x2 system ``E_F M E_F^T lam = x_u - E a_0``. Everything
    that does not depend on ``psi`` is factorised once per set of held limits, so a
    re-solve is one product with ``psi`` and a 2x2 solve. The result is accepted only when
    it satisfies the KKT conditions (limits, multiplier signs, the equality); otherwise
    :func:`solve_box_qp` solves the problem from scratch and its limits are used next time.

    Args:
        h, f: Cost (n, n) positive definite and (n,).
        bmat: (K, 2, n) maps of the variables to the K ZMP targets.
        base: (K, 2) the targets at ``a = 0``.
        lb, ub: Bounds (n,).
        start: Initial guess for the general solver.
    """

    def __init__(self, h: np.ndarray, f: np.ndarray, bmat: np.ndarray, base: np.ndarray,
                 lb: np.ndarray, ub: np.ndarray, start: np.ndarray | None = None) -> None:
        self.h, self.f = np.ascontiguousarray(h, float), np.ascontiguousarray(f, float)
        self.lb, self.ub = np.ascontiguousarray(lb, float), np.ascontiguousarray(ub, float)
        self.bmat = np.ascontiguousarray(bmat, float)
        self.base = np.ascontiguousarray(base, float)
        self.start = start
        self.n = h.shape[0]
        self._k = bmat.shape[0]
        self._bflat = self.bmat.reshape(self._k, 2 * self.n)
        scale = 1.0 + np.abs(lb).max() + np.abs(ub).max()
        # Rows lo, hi (a limit crossed beyond these: not the held ones), lb, ub.
        self.limits = np.array([lb - 1e-10 * scale, ub + 1e-10 * scale, lb, ub], dtype=float)
        self._factors: dict[bytes, tuple | None] = {}
        self._last_factor: tuple | None = None
        self.active: np.ndarray | None = None   # limits held by the last exact solution
        self.solves = 0                          # calls of solve
        self.fast_solves = 0                     # of which reused a factorisation

    def matrices(self, psi: np.ndarray, x_u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(E, beta)`` of the boundedness equality for weights ``psi`` (K,)."""
        e = (psi @ self._bflat).reshape(2, self.n)
        return e, x_u - psi @ self.base

    def factor(self, active: np.ndarray) -> tuple | None:
        """Everything of the KKT solution with limits ``active`` held that ``psi`` leaves:
        ``(q, fac, active)`` for :func:`~bipedplan_ros.fast.kernels.parametric_solve` (``fac`` =
        a0, g0, sign; ``active`` a copy, what the solution reports as held), or None when
        those limits leave fewer than two variables free or a singular system. Cached per
        set of limits (the planner computes it ahead for a coming touchdown)."""
        last = self._last_factor
        if last is not None and active is last[2]:     # (the limits it returned last time)
            return last
        key = active.tobytes()
        if key in self._factors:
            self._last_factor = out = self._factors[key]
            return out
        act = np.ascontiguousarray(active, dtype=np.int64)       # (bool when relaxed)
        n_held = int(np.count_nonzero(act))
        q = np.empty((self._k, 4 * self.n + 4 + 2 * n_held))
        vec = np.empty(self.n + 2 * n_held)
        status = kernels.factor_limits(self.h, self.f, self.bmat, self.base, self.lb, self.ub,
                                       act, q, vec)
        out = (q, vec, active.copy()) if status == kernels.OK else None
        if len(self._factors) > 16:
            self._factors.clear()
        self._factors[key] = out
        self._last_factor = out
        return out

    def solve(self, psi: np.ndarray, x_u: np.ndarray,
              warm: np.ndarray | None = None) -> tuple[BoxQPResult, np.ndarray, np.ndarray]:
        """Solve for weights ``psi`` (K,) and capture point ``x_u`` (2,).

        ``warm`` (limits to try first) defaults to those of the last exact solution.
        Returns ``(result, E, beta)``.
        """
        self.solves += 1
        if warm is None:
            warm = self.active
        if warm is not None:
            fac = self.factor(warm)
            if fac is not None:
                sol = self._fast(fac, psi, x_u)
                if sol is not None:
                    self.fast_solves += 1
                    return sol
        return self._exact(psi, x_u, warm)

    def _exact(self, psi: np.ndarray, x_u: np.ndarray, warm: np.ndarray | None):
        """:func:`solve_box_qp` from ``warm``; its limits are the next warm start."""
        e, beta = self.matrices(psi, x_u)
        sol = solve_box_qp(self.h, self.f, e, beta, self.lb, self.ub, self.start, warm)
        self.active = sol.active if sol.feasible else None
        return sol, e, beta

    def _fast(self, fac, psi, x_u):
        """The KKT solution for the held limits of ``fac``, or None if it is not the minimiser
        (:func:`~bipedplan_ros.fast.kernels.parametric_solve`: the problem is tiny, numpy's
        per-call cost would dominate)."""
        q, vec, active = fac
        n = self.n
        a = np.empty(n)
        e = np.empty(2 * n)
        out = np.empty(4)
        status = kernels.parametric_solve(np.ascontiguousarray(psi, dtype=float), q, vec, n,
                                          self.limits, np.ascontiguousarray(x_u, dtype=float),
                                          FEASIBILITY_TOL, a, e, out)
        if status != kernels.OK:
            return None
        return BoxQPResult(a, out[2:], True, active, 1), e.reshape(2, n), out[:2]
