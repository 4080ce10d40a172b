# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The footstep QP of one horizon, re-solved for every measured state from its held limits.

The fast path (the KKT solution for the limits the last solution held, compiled in
:mod:`bipedplan_ros.fast.qp`) is a public, tested method: :meth:`ParametricBoxQP.solve`
takes it when it gives the minimiser and falls back to the exact solver
(:func:`~bipedplan_ros.online.boxqp.solve_box_qp`) otherwise; the planner's one-call
replan (:meth:`ParametricBoxQP.replan_held`, :mod:`bipedplan_ros.fast.replan`) uses the same
factorisation.
"""

from __future__ import annotations

import numpy as np

from ..core.qp import BoxQPResult, FEASIBILITY_TOL, PENALTY, solve_box_qp
from ..fast._jit import COMPILED, direct
from ..fast.closest import active_set, boundedness_rows, closest_plan
from ..fast.qp import factor_limits, parametric_solve, settle_limits
from ..fast.replan import replan_closest, replan_settle, replan_walk
from ..fast.status import BAD_SCRATCH, NOT_MINIMISER, OK, OVERLAP, Status, TOO_FAR

# (Their arguments are the horizon's own buffers and the planner's state rows: _jit.direct.)
_replan_walk, _replan_settle, _replan_closest = (direct(replan_walk), direct(replan_settle),
                                                 direct(replan_closest))

#: A replan kernel's statuses with a plan (OVERLAP, TOO_FAR: only its piece tables failed)
PLANNED = (OK, OVERLAP, TOO_FAR)
SETTLE_STEPS = 12        # active-set steps tried on the compiled factorisations
CLOSEST_ITERATIONS = 60  # iterations of the compiled solvers from the plan closest to bounded


class ParametricBoxQP:
    r"""The footstep QP of one horizon, re-solved for every measured state.

    Between two touchdowns the planner's QP keeps its cost, its limits and the affine map
    from the variables to the ZMP targets, ``v_k = base_k + B_k a``; only the weights of the
    boundedness row change with time and state:

    .. math:: E(\psi) = \sum_k \psi_k B_k, \qquad
              \beta(\psi, x_u) = x_u - \sum_k \psi_k\, base_k .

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
        limits: The rows of :attr:`limits` when they are made already (``horizon_qp``'s).
    """

    def __init__(self, h: np.ndarray, f: np.ndarray, bmat: np.ndarray, base: np.ndarray,
                 lb: np.ndarray, ub: np.ndarray, start: np.ndarray | None = None,
                 limits: np.ndarray | None = None) -> None:
        self.h, self.f = np.ascontiguousarray(h, float), np.ascontiguousarray(f, float)
        self.lb, self.ub = np.ascontiguousarray(lb, float), np.ascontiguousarray(ub, float)
        self.bmat = np.ascontiguousarray(bmat, float)
        self.base = np.ascontiguousarray(base, float)
        self.start = start
        self.n = h.shape[0]
        self._k = bmat.shape[0]
        self._bflat = self.bmat.reshape(self._k, 2 * self.n)
        if limits is None:
            scale = 1.0 + np.abs(lb).max() + np.abs(ub).max()
            # Rows lo, hi (a limit crossed beyond these: not the held ones), lb, ub.
            limits = np.array([lb - 1e-10 * scale, ub + 1e-10 * scale, lb, ub], dtype=float)
        self.limits = limits
        # (replan_settle's QP group: the same arrays, one tuple)
        self._problem = (self.h, self.f, self.bmat, self.base, self.lb, self.ub, limits,
                         FEASIBILITY_TOL, SETTLE_STEPS)
        self._closest_problem = (self.h, self.f, self.bmat, self.base, self.lb, self.ub, limits,
                                 PENALTY, FEASIBILITY_TOL, CLOSEST_ITERATIONS, SETTLE_STEPS)
        self._factors: dict[bytes, tuple | None] = {}
        self._last_factor: tuple | None = None
        self.active: np.ndarray | None = None   # limits held by the last exact solution
        self.closest: np.ndarray | None = None  # ... by the last one closest to bounded
        self._start_point: np.ndarray | None = None
        self.solves = 0                          # calls of solve
        self.fast_solves = 0                     # of which reused a factorisation

    def matrices(self, psi: np.ndarray, x_u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(E, beta)`` of the boundedness equality for weights ``psi`` (K,)."""
        e = (psi @ self._bflat).reshape(2, self.n)
        return e, x_u - psi @ self.base

    def factor(self, active: np.ndarray) -> tuple | None:
        """Everything of the KKT solution with limits ``active`` held that ``psi`` leaves.

        ``(q, fac, active, group)`` for :func:`~bipedplan_ros.fast.qp.parametric_solve` (``fac`` =
        a0, g0, sign; ``active`` a copy, what the solution reports as held; ``group`` the replan
        kernel's ``factor`` argument), or None when those limits leave fewer than two variables
        free or a singular system. Cached per set of limits (the planner computes it ahead for a
        coming touchdown).
        """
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
        status = factor_limits(self.h, self.f, self.bmat, self.base, self.lb, self.ub, act, q,
                               vec)
        out = ((q, vec, active.copy(), (q, vec, self.limits, self.n, FEASIBILITY_TOL))
               if status == Status.OK else None)
        if len(self._factors) > 16:
            self._factors.clear()
        self._factors[key] = out
        self._last_factor = out
        return out

    def solve(self, psi: np.ndarray, x_u: np.ndarray,
              warm: np.ndarray | None = None) -> tuple[BoxQPResult, np.ndarray, np.ndarray]:
        """Solve for weights ``psi`` (K,) and capture point ``x_u`` (2,).

        From the held limits ``warm`` (default: those of the last exact solution) when they give
        the minimiser, else exactly. Returns ``(result, E, beta)``.
        """
        self.solves += 1
        if warm is None:
            warm = self.active
        if warm is not None:
            fac = self.factor(warm)
            if fac is not None:
                sol = self.held_solution(fac, psi, x_u)
                if sol is not None:
                    self.fast_solves += 1
                    return sol
        return self.exact(psi, x_u, warm)

    def exact(self, psi: np.ndarray, x_u: np.ndarray,
              warm: np.ndarray | None = None) -> tuple[BoxQPResult, np.ndarray, np.ndarray]:
        """The minimiser from ``warm``, compiled where it can be; its limits are the next start.

        Where no plan within the limits is bounded, the plan closest to it by the compiled
        solver (:mod:`bipedplan_ros.fast.closest`) from the limits the last such plan held; where
        one is, the compiled active-set steps (:meth:`_settled`), else the compiled primal active
        set from the closest plan. numpy's solver decides what those leave (a singular face).
        """
        sol = None
        if COMPILED:
            e, beta = np.empty((2, self.n)), np.empty(2)
            psi = np.ascontiguousarray(psi, dtype=float)
            x_u = np.ascontiguousarray(x_u, dtype=float)
            if not boundedness_rows(self.bmat, self.base, psi, x_u, self.lb, self.ub, e, beta):
                sol = self._closest(e, beta)
            else:
                sol = self._settled(psi, x_u, warm)
                if sol is None:
                    sol = self._from_closest(e, beta)
        else:
            e, beta = self.matrices(psi, x_u)
        if sol is None:
            sol = solve_box_qp(self.h, self.f, e, beta, self.lb, self.ub, self.start, warm,
                               self.closest)
        self.active = sol.active if sol.feasible else None
        self.closest = None if sol.feasible else sol.active
        return sol, e, beta

    def _settled(self, psi: np.ndarray, x_u: np.ndarray,
                 warm: np.ndarray | None) -> BoxQPResult | None:
        """The bounded plan by the compiled active-set steps (:meth:`settle`).

        From ``warm``, else the limits the last solution held (bounded or closest to it), else
        those the clipped cost minimiser meets (where :func:`solve_box_qp` starts). None when they
        do not settle (then :func:`solve_box_qp`).
        """
        start = warm if warm is not None else (
            self.active if self.active is not None else self.closest)
        if start is None:
            x = self._clipped_start()
            start = np.where(x <= self.lb, 1, np.where(x >= self.ub, -1, 0))
        held = self.settle(psi, x_u, start=start)
        fac = self.factor(held) if held is not None else None
        out = self.held_solution(fac, psi, x_u) if fac is not None else None
        return out[0] if out is not None else None

    def _from_closest(self, e: np.ndarray, beta: np.ndarray) -> BoxQPResult | None:
        """The bounded plan by the compiled primal active set from the plan closest to bounded.

        (Which meets the equality to the penalty's residual.) None when either does not converge
        or the equality is missed.
        """
        closest = self._closest(e, beta)
        if closest is None:
            return None
        x, work = closest.a, closest.active
        e = np.ascontiguousarray(e)
        iterations = active_set(self.h, self.f, e, np.ascontiguousarray(beta), self.lb, self.ub,
                                x, work, CLOSEST_ITERATIONS)
        if iterations <= 0:
            return None
        residual = e @ x - beta
        if not np.abs(residual).max() <= FEASIBILITY_TOL:
            return None
        return BoxQPResult(x, residual, True, work, iterations)

    def _clipped_start(self) -> np.ndarray:
        """The general solver's first guess: ``start`` or the cost minimiser, clipped."""
        if self._start_point is None:
            x0 = (np.linalg.solve(self.h, -self.f) if self.start is None
                  else np.asarray(self.start, dtype=float))
            self._start_point = np.minimum(np.maximum(x0, self.lb), self.ub)   # (np.clip)
        return self._start_point

    def _closest(self, e: np.ndarray, beta: np.ndarray) -> BoxQPResult | None:
        """The penalised box QP of :func:`solve_box_qp`, compiled (None: it did not converge).

        From the limits the last plan closest to bounded held, else those of the last bounded one
        (the first state that cannot be bounded is near it), else the clipped cost minimiser's.
        """
        x = self._clipped_start().copy()
        held = self.closest if self.closest is not None else self.active
        if held is not None:
            work = held.astype(np.int64)
        else:
            work = np.where(x <= self.lb, 1, np.where(x >= self.ub, -1, 0)).astype(np.int64)
        iterations = closest_plan(self.h, self.f, e, beta, PENALTY, self.lb, self.ub, x, work,
                                  CLOSEST_ITERATIONS)
        if iterations <= 0:
            return None
        residual = e @ x - beta
        return BoxQPResult(x, residual, bool(np.abs(residual).max() <= FEASIBILITY_TOL), work,
                           iterations)

    def held_solution(self, fac: tuple, psi: np.ndarray,
                      x_u: np.ndarray) -> tuple[BoxQPResult, np.ndarray, np.ndarray] | None:
        """The KKT solution for the held limits of ``fac`` (:meth:`factor`).

        Or None if it is not the minimiser (:func:`~bipedplan_ros.fast.qp.parametric_solve`).
        """
        q, vec, active, _ = fac
        n = self.n
        a = np.empty(n)
        e = np.empty(2 * n)
        out = np.empty(4)
        status = parametric_solve(np.ascontiguousarray(psi, dtype=float), q, vec, n,
                                  self.limits, np.ascontiguousarray(x_u, dtype=float),
                                  FEASIBILITY_TOL, a, e, out)
        if status != Status.OK:
            return None
        return BoxQPResult(a, out[2:], True, active, 1), e.reshape(2, n), out[:2]

    def settle(self, psi: np.ndarray, x_u: np.ndarray, max_steps: int = SETTLE_STEPS,
               start: np.ndarray | None = None) -> np.ndarray | None:
        """The limits the minimiser holds.

        Found from ``start`` or the last held ones (or, after plans that could not be bounded,
        those the last such plan held) by primal-dual active-set steps on compiled
        factorisations in one compiled call (:func:`~bipedplan_ros.fast.qp.settle_limits`):
        limits crossed join, held ones whose multiplier has the wrong sign leave. A noisy state
        usually changes one or two limits, which this finds in a step or two instead of a solve
        from scratch. None when it does not settle in ``max_steps`` (or leaves fewer than two
        variables free): then :meth:`exact`.
        """
        active = start if start is not None else (
            self.active if self.active is not None else self.closest)
        if active is None:
            return None
        held = np.array(active, dtype=np.int64)
        status = settle_limits(self.h, self.f, self.bmat, self.base, self.lb, self.ub,
                               self.limits, np.ascontiguousarray(psi, dtype=float),
                               np.ascontiguousarray(x_u, dtype=float), held, max_steps)
        return held if status == Status.OK else None

    def replan_held(self, t: float, state: tuple, horizon: tuple, walk: tuple, layout: tuple,
                    out: tuple) -> tuple | None:
        """:meth:`held_solution` at ``t`` fused with the plan's arithmetic in one compiled call.

        The call is :func:`~bipedplan_ros.fast.replan.replan_walk`: the weights, this solve, the
        rows of ZMP values and footholds (the tail's kept within reach), the piece tables and the
        first step's check, into ``out`` = (scratch, rows, sources); ``layout`` is
        :func:`~bipedplan_ros.fast.replan.scratch_layout`'s. Returns ``(result, status, clear)``
        (the kernel's), or None when there are no held limits or they are not the minimiser's
        (then :meth:`exact`).
        """
        active = self.active
        fac = self._last_factor
        if fac is None or active is not fac[2]:   # (:meth:`factor`'s first test, here)
            fac = self.factor(active) if active is not None else None
            if fac is None:
                return None
            self.active = fac[2]      # (the same limits: the next replan finds them by identity)
        status, clear = _replan_walk(t, state, horizon, fac[3], walk, out)
        if status == NOT_MINIMISER or status == BAD_SCRATCH:
            return None
        self.solves += 1
        self.fast_solves += 1
        return _replanned(out, layout, True, fac[2], 1, status, clear)

    def replan_settled(self, t: float, state: tuple, horizon: tuple, walk: tuple, layout: tuple,
                       out: tuple) -> tuple | None:
        """:meth:`replan_held` where the held limits are not the minimiser's, in one compiled call.

        The limits it holds are found by active-set steps from the held ones first (as
        :meth:`settle`; :func:`~bipedplan_ros.fast.replan.replan_settle`) and held from now on;
        their factorisation is made when next needed (:meth:`factor`: a planner does it in idle
        time). Returns what :meth:`replan_held` does, or None when there are no held limits or
        they do not settle (then :meth:`exact`).
        """
        if self.active is None:
            return None
        held = np.array(self.active, dtype=np.int64)
        status, clear = _replan_settle(t, state, horizon, self._problem, walk, out, held)
        if status not in PLANNED:
            return None
        self.active = held
        self.solves += 1
        return _replanned(out, layout, True, held, 1, status, clear)

    def replan_closest(self, t: float, state: tuple, horizon: tuple, walk: tuple, layout: tuple,
                       out: tuple, settle: bool = True) -> tuple | None:
        """:meth:`replan_held` from the limits of the last plan closest to bounded (else held).

        What :meth:`exact` solves from them (the plan closest to bounded, or where a plan is
        bounded again, the minimiser by :meth:`_settled` or :meth:`_from_closest`), fused with the
        plan's arithmetic in one compiled call (:func:`~bipedplan_ros.fast.replan.replan_closest`).
        ``settle`` false: the active-set steps from the held limits were just tried (by
        :meth:`replan_settled`) and are not tried again. Returns what :meth:`replan_held` does
        (``clear`` false for a plan not bounded), or None when there are no such limits or a
        solver did not converge (then :meth:`exact`).
        """
        start = self.closest if self.closest is not None else self.active
        if start is None:
            return None
        x = self._clipped_start().copy()
        work = start.astype(np.int64)
        status, clear, feasible, iterations = _replan_closest(
            t, state, horizon, self._closest_problem, walk, out, x, work, settle)
        if status not in PLANNED:
            return None
        self.active = work if feasible else None
        self.closest = None if feasible else work
        return _replanned(out, layout, bool(feasible), work, iterations, status, clear)


def _replanned(out: tuple, layout: tuple, feasible: bool, active: np.ndarray, iterations: int,
               status: int, clear: int) -> tuple:
    """``(result, status, clear)`` of a replan kernel that wrote ``out`` (``layout``'s scratch)."""
    scratch = out[0]
    o_a, o_e, o_out, o_breaks = layout[:4]
    return (BoxQPResult(scratch[o_a:o_e], scratch[o_out + 2:o_breaks], feasible, active,
                        iterations), status, clear)
