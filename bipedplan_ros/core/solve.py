# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Solving the design system :math:`C\alpha = b` (Section III-B/C and IV-B of the paper).

Square systems have one solution; underdetermined ones (19) the family (20),
:math:`\alpha = C^+ b + (I - C^+ C) v`, whose spare degrees of freedom
:func:`solve_design` fixes by a given ``v``, by the paper's kernel coordinates ``k``
(:func:`paper_nullspace_vectors`) or by a weighted cost. Bounds on :math:`\alpha` make it
a quadratic program, solved exactly by the active-set method of :mod:`bipedplan_ros.core.qp`
(the one the footstep QP uses too).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import lsq_linear

from .basis import ArrayLike
from .qp import active_set_qp, feasible_point
from ..exceptions import DesignError, InvalidInput

#: Default absolute tolerance on :math:`\|C\alpha - b\|` for an exact solution [m].
RESIDUAL_TOL = 1e-9


@dataclass(frozen=True)
class DesignResult:
    r"""Solution of :math:`C\alpha = b`.

    Attributes:
        alpha: The design parameters, shape (q,).
        residual: :math:`\|C\alpha - b\|_2`.
        rank: Numerical rank of :math:`C`.
        nullspace_dim: :math:`q - \mathrm{rank}(C)`, the spare degrees of freedom.
        method: ``'solve'``, ``'pseudoinverse'``, ``'nullspace'``, ``'cost'`` or ``'bounded'``.
        active_lower, active_upper: Indices of parameters held at a bound.
        unbounded: With bounds, the design the spare degrees of freedom asked for before
            them (``v``, ``k``, the cost's minimiser or :math:`C^+ b`); it differs from
            ``alpha`` when the bounds replaced it. None without bounds.
    """

    alpha: np.ndarray
    residual: float
    rank: int
    nullspace_dim: int
    method: str
    active_lower: tuple[int, ...] = ()
    active_upper: tuple[int, ...] = ()
    unbounded: np.ndarray | None = None


def _rank_and_null(C: np.ndarray) -> tuple[int, np.ndarray]:
    """Numerical rank and an orthonormal basis (q, q - r) of the null space of C."""
    q = C.shape[1]
    _, s, vt = np.linalg.svd(C)
    tol = max(C.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)
    rank = int(np.sum(s > tol))
    return rank, vt[rank:].T.reshape(q, q - rank)


def paper_nullspace_vectors(C: np.ndarray) -> np.ndarray:
    r"""Null-space directions in the normalisation of Section IV-B, shape (q, q - r).

    For a one-dimensional null space the vector :math:`n` with last entry :math:`-1`,
    divided by :math:`\|n\|^2`, so that :math:`\alpha = C^+ b + k\, n/\|n\|^2` is the
    paper's two-step family: with :math:`C \propto [1,\ e^{-\omega\Delta_{21}}]`,
    :math:`n/\|n\|^2 = [e^{-\omega\Delta_{21}},\ -1]/(1 + e^{-2\omega\Delta_{21}})`.
    For a larger null space (or a null vector ending in 0) the orthonormal SVD basis.
    """
    C = np.atleast_2d(np.asarray(C, dtype=float))
    _, null = _rank_and_null(C)
    if null.shape[1] == 1 and abs(null[-1, 0]) > 1e-12:
        n = -null[:, 0] / null[-1, 0]
        return (n / float(n @ n))[:, None]
    return null


def _check_system(C: ArrayLike, b: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """``(C, b)`` as float arrays of shapes (p, q) and (p,), or InvalidInput."""
    C = np.atleast_2d(np.asarray(C, dtype=float))
    b = np.atleast_1d(np.asarray(b, dtype=float))
    if C.ndim != 2 or b.shape != (C.shape[0],):
        raise InvalidInput(f'C must be (p, q) and b (p,), got {C.shape} and {b.shape}')
    if C.shape[1] == 0:
        raise InvalidInput('there is no design parameter (no free step)')
    if not (np.all(np.isfinite(C)) and np.all(np.isfinite(b))):
        raise InvalidInput('C and b must be finite')
    return C, b


def _vector(name: str, value: ArrayLike | None, size: int, default: float) -> np.ndarray:
    """``value`` as a (size,) array: ``default`` everywhere for None, a scalar repeated."""
    if value is None:
        return np.full(size, default)
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(size, float(arr))
    if arr.shape != (size,):
        raise InvalidInput(f'{name} must have {size} entries, got shape {arr.shape}')
    return arr


def _weight_matrix(weights: ArrayLike | None, size: int) -> np.ndarray:
    """The cost's :math:`W`: identity for None, a diagonal from a vector, or the matrix."""
    if weights is None:
        return np.eye(size)
    w = np.asarray(weights, dtype=float)
    if w.ndim <= 1:
        w = _vector('weights', w, size, 1.0)
        if np.any(~np.isfinite(w)) or np.any(w <= 0.0):
            raise InvalidInput(f'weights must be positive and finite, got {w.tolist()}')
        return np.diag(w)
    if w.shape != (size, size) or not np.all(np.isfinite(w)):
        raise InvalidInput(f'weight matrix must be finite ({size}, {size}), got {w.shape}')
    if np.linalg.matrix_rank(w) < size:
        raise InvalidInput('weight matrix W must be nonsingular')
    return w


def _cost(v: ArrayLike | None, k: ArrayLike | None, weights: ArrayLike | None,
          reference: ArrayLike | None, q: int) -> tuple[np.ndarray, np.ndarray | None]:
    r"""The cost's :math:`W` and :math:`\alpha_{ref}`, the latter None when no cost is asked.

    The spare degrees of freedom are fixed one way only, so ``v``, ``k`` and a cost
    (``weights`` or ``reference``) exclude each other. :math:`W` (the identity without
    ``weights``) is returned either way: the bounded QP measures its distance with it.
    """
    cost = weights is not None or reference is not None
    if sum(x is not None for x in (v, k)) + cost > 1:
        raise InvalidInput('give at most one of v, k, or a cost (weights/reference)')
    W = _weight_matrix(weights, q)
    ref = _vector('reference', reference, q, 0.0)
    return W, ref if cost else None


def solve_design(C: ArrayLike, b: ArrayLike, *, v: ArrayLike | None = None,
                 k: ArrayLike | None = None, weights: ArrayLike | None = None,
                 reference: ArrayLike | None = None, lower: ArrayLike | None = None,
                 upper: ArrayLike | None = None, tol: float = RESIDUAL_TOL) -> DesignResult:
    r"""Solve :math:`C\alpha = b` exactly, using spare degrees of freedom as asked.

    - Full column rank: the unique solution (``'solve'``). Dependent rows that agree (a
      repeated constraint) are consistent, not an error: the system is the underdetermined
      one of its rank.
    - Underdetermined (19): the general solution (20)

      .. math:: \alpha = C^+ b + (I - C^+ C) v

      with ``v`` given (``'nullspace'``), or with the kernel coordinates ``k`` of IV-B
      (:func:`paper_nullspace_vectors`), or with ``v`` chosen to minimise
      :math:`\|W(\alpha - \alpha_{ref})\|^2` in closed form (``'cost'``):
      :math:`\alpha = C^+ b - N (WN)^+ W (C^+ b - \alpha_{ref})`, :math:`N` an orthonormal
      null-space basis; with none of these the minimum-norm :math:`C^+ b`
      (``'pseudoinverse'``).
    - With ``lower``/``upper`` bounds: the same cost (or the distance to the unbounded
      choice of ``v``/``k``) minimised exactly subject to the bounds by an active-set QP
      (``'bounded'``).

    Args:
        C: Constraint matrix, shape (p, q).
        b: Right-hand side, shape (p,).
        v: Null-space vector of (20), shape (q,).
        k: Kernel coordinates, shape (q - r,) (a scalar for one spare dof).
        weights: Positive diagonal (q,) or nonsingular matrix (q, q) :math:`W`.
        reference: :math:`\alpha_{ref}`, shape (q,) (default 0).
        lower: Lower bounds on :math:`\alpha` [m] (scalar or (q,); None for none).
        upper: Upper bounds on :math:`\alpha` [m] (scalar or (q,); None for none).
        tol: Largest accepted :math:`\|C\alpha - b\|` [m], relative to
            :math:`\max(1, \|b\|)`.

    Raises:
        DesignError: an inconsistent system (least-squares residual above ``tol``; a free
            parameter with no effect is named) or infeasible bounds; it carries the residual
            and the least-squares (or best bounded) :math:`\alpha`.
        InvalidInput: malformed arrays, or ``v``/``k`` together with a cost.
    """
    C, b = _check_system(C, b)
    rank, null = _rank_and_null(C)
    pinv = np.linalg.pinv(C)
    alpha_ls = pinv @ b
    scale = max(1.0, float(np.linalg.norm(b)))
    _require_consistent(C, b, rank, alpha_ls, tol * scale)
    q = C.shape[1]
    dim = q - rank
    W, ref = _cost(v, k, weights, reference, q)
    alpha, method = _spare_choice(C, pinv, alpha_ls, null, v, k, W, ref)
    if lower is None and upper is None:
        return DesignResult(alpha, float(np.linalg.norm(C @ alpha - b)), rank, dim, method)
    # Bounded: the cost, or else the distance to the unbounded choice (pseudoinverse, v, k).
    x, held = _bounded(C, b, rank, W, alpha if ref is None else ref, lower, upper, tol * scale)
    return DesignResult(x, float(np.linalg.norm(C @ x - b)), rank, dim, 'bounded',
                        tuple(int(i) for i in np.flatnonzero(held == 1)),
                        tuple(int(i) for i in np.flatnonzero(held == -1)), alpha)


def _spare_choice(C: np.ndarray, pinv: np.ndarray, alpha_ls: np.ndarray, null: np.ndarray,
                  v: ArrayLike | None, k: ArrayLike | None, W: np.ndarray,
                  ref: np.ndarray | None) -> tuple[np.ndarray, str]:
    r"""The solution (20) the spare degrees of freedom pick, and the method's name.

    ``v`` or the kernel coordinates ``k`` given, or the cost's minimiser when ``ref`` is
    given (:math:`\alpha = C^+ b - N (WN)^+ W (C^+ b - \alpha_{ref})`), else
    :math:`C^+ b`.
    """
    q = C.shape[1]
    dim = null.shape[1]
    if v is not None:
        return alpha_ls + (np.eye(q) - pinv @ C) @ _vector('v', v, q, 0.0), 'nullspace'
    if k is not None:
        if dim == 0:
            raise InvalidInput('k given but the constraints leave no spare degree of freedom')
        return alpha_ls + paper_nullspace_vectors(C) @ _vector('k', k, dim, 0.0), 'nullspace'
    if ref is not None and dim > 0:
        wn = W @ null
        return alpha_ls - null @ (np.linalg.pinv(wn) @ (W @ (alpha_ls - ref))), 'cost'
    return alpha_ls, 'solve' if dim == 0 else 'pseudoinverse'


def _require_consistent(C: np.ndarray, b: np.ndarray, rank: int, alpha_ls: np.ndarray,
                        tol: float) -> None:
    """DesignError for an inconsistent system; dependent rows that agree are no error.

    It carries the least-squares residual and alpha. A free parameter whose column of C is
    0 (a step so long after t0 that its influence underflows) is named as the reason.
    """
    p, q = C.shape
    residual_ls = float(np.linalg.norm(C @ alpha_ls - b))
    if residual_ls <= tol:
        return
    details = {'rank': rank, 'shape': (p, q)}
    idle = [int(j) for j in np.flatnonzero(np.all(np.abs(C) < 1e-300, axis=0))]
    if idle:
        which = (f'the free step has no effect on the constraints (column {idle[0]} of C is 0'
                 if q == 1 or len(idle) == 1 else
                 f'the free steps {idle} have no effect on the constraints (their columns '
                 'of C are 0')
        message = (f'{which}: e.g. a step so long after t0 that exp(-omega (t_i - t0)) '
                   'underflows)')
    elif p == q:
        message = (f'the {p}x{q} constraint matrix is singular (rank {rank}) and the '
                   'constraints are inconsistent')
    else:
        message = f'the constraints are inconsistent (rank {rank} < {p} rows)'
    raise DesignError(f'{message}; least-squares residual {residual_ls:.3g}',
                      residual=residual_ls, alpha=alpha_ls, details=details)


def _independent_rows(C: np.ndarray, b: np.ndarray,
                      rank: int) -> tuple[np.ndarray, np.ndarray]:
    r"""Rows spanning the same equality as the consistent ``C alpha = b``, ``rank`` of them.

    The active-set method needs independent equality rows (its KKT matrix is singular
    otherwise); :math:`U_r^T C\alpha = U_r^T b` from the SVD :math:`C = U S V^T`.
    """
    if rank == C.shape[0]:
        return C, b
    u, s, vt = np.linalg.svd(C, full_matrices=False)
    return s[:rank, None] * vt[:rank], u[:, :rank].T @ b


def _bounded(C: np.ndarray, b: np.ndarray, rank: int, W: np.ndarray, ref: np.ndarray,
             lower: ArrayLike | None, upper: ArrayLike | None,
             tol: float) -> tuple[np.ndarray, np.ndarray]:
    r"""Minimise :math:`\|W(\alpha - ref)\|^2` on :math:`C\alpha = b` within the bounds.

    Returns ``(alpha, held)`` (+1 at the lower bound, -1 at the upper, 0 free); raises
    DesignError when no alpha within the bounds meets the constraints (with the bounded
    least-squares alpha and its residual) or when the active set does not settle.
    """
    q = C.shape[1]
    lo = _vector('lower', lower, q, -np.inf)
    hi = _vector('upper', upper, q, np.inf)
    if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
        raise InvalidInput(f'bounds must satisfy lower <= upper, got {lo.tolist()} and '
                           f'{hi.tolist()}')
    H = W.T @ W
    g = -H @ ref
    rows, rhs = _independent_rows(C, b, rank)

    def minimise(start: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        sol = active_set_qp(H, g, rows, rhs, lo, hi, start, max_iter=50 * (q + 1))
        if sol.converged and np.linalg.norm(C @ sol.x - b) <= tol:
            return sol.x, sol.active
        return None

    vertex = feasible_point(C, b, lo, hi)
    found = None if vertex is None else minimise(vertex)
    if found is not None:
        return found
    # No LP vertex (or none the active set could finish from): the bounded least squares
    # tells an infeasible design from a hard one.
    best = lsq_linear(C, b, bounds=(lo, hi), method='bvls')
    residual = float(np.linalg.norm(C @ best.x - b))
    if residual > tol:
        raise DesignError(f'no step lengths within the bounds satisfy the constraints: best '
                          f'residual {residual:.3g}', residual=residual, alpha=best.x,
                          details={'lower': lo.tolist(), 'upper': hi.tolist()})
    found = minimise(np.clip(best.x, lo, hi))
    if found is None:
        x = np.clip(best.x, lo, hi)
        raise DesignError('the bounded design did not converge',
                          residual=float(np.linalg.norm(C @ x - b)), alpha=x)
    return found
