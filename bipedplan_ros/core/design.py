# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Simultaneous CoM/ZMP design: Section III of the paper as a library.

The desired ZMP is an affine family in the design parameters :math:`\\alpha` (eq. (16)),

.. math:: p(t) = p_0(t) + \\sum_i \\alpha_i u_i(t),

where :math:`p_0` collects everything that is fixed (the foothold before the first step, the
steps whose length is given) and :math:`u_i` are unit bases (step, cubic, or the
swing-compensated equivalents of :mod:`bipedplan_ros.core.swing`). Every specification the paper
uses is linear in :math:`\\alpha`, so it becomes one row of :math:`C\\alpha = b`, built here
from the exact integrals of :mod:`bipedplan_ros.core.basis` for any basis:

- boundedness (4)/(17) from the actual initial state :math:`(x_0, \\dot x_0)` at
  :math:`t_0`: :math:`\\sum_i \\alpha_i x_u^*(t_0; u_i) = x_0 + \\dot x_0/\\omega -
  x_u^*(t_0; p_0)`;
- CoM velocity or position at a final time :math:`T` (for the bounded solution
  :math:`x_u(T) = x_u^*(T; p)` and
  :math:`x_s(T) = e^{-\\omega(T - t_0)} x_s(t_0) + S(T; t_0, p)`);
- total distance :math:`p(\\infty) = L` and fixed step lengths :math:`\\alpha_j = a`.

:func:`solve_design` then solves the system: square, underdetermined (19)-(20) with a given
null-space vector or a weighted cost, and with bounds on :math:`\\alpha` by an exact
active-set quadratic program. The one-variable-step closed forms (10)-(15) are
:func:`variable_step_length`, :func:`variable_step_time` and :func:`capture_point_step`.

No quadrature and no time stepping happen here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .basis import ArrayLike, PiecewisePolynomial
from ..exceptions import DesignError, InvalidInput
from .lip import LipTrajectory, check_omega, check_state

#: Default absolute tolerance on :math:`\|C\alpha - b\|` for an exact solution [m].
RESIDUAL_TOL = 1e-9


def _finite(name: str, value: float) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InvalidInput(f'{name} must be a number, got {value!r}') from None
    if not math.isfinite(value):
        raise InvalidInput(f'{name} must be finite, got {value!r}')
    return value


# ------------------------------------------------------------------------ the ZMP family
@dataclass(frozen=True)
class ZmpFamily:
    """An affine family of trajectories :math:`p(t) = p_0(t) + \\sum_i \\alpha_i u_i(t)` (16).

    Used for the desired ZMP, for the swing foot's horizontal motion (24) and for the
    equivalent ZMP (23); each is linear in the same :math:`\\alpha`.

    Attributes:
        offset: The fixed part :math:`p_0` [m].
        bases: The unit bases :math:`u_i`, one per design parameter.
    """

    offset: PiecewisePolynomial
    bases: tuple[PiecewisePolynomial, ...]

    @classmethod
    def from_bases(cls, bases: Sequence[PiecewisePolynomial],
                   offset: PiecewisePolynomial | float = 0.0) -> 'ZmpFamily':
        """Build a family from bases and a fixed part (a trajectory or a constant [m])."""
        if not isinstance(offset, PiecewisePolynomial):
            offset = PiecewisePolynomial.constant(_finite('offset', offset))
        return cls(offset, tuple(bases))

    @property
    def size(self) -> int:
        """Number of design parameters :math:`q`."""
        return len(self.bases)

    def _alpha(self, alpha: ArrayLike) -> np.ndarray:
        alpha = np.atleast_1d(np.asarray(alpha, dtype=float))
        if alpha.shape != (self.size,):
            raise InvalidInput(f'alpha must have {self.size} entries, got shape {alpha.shape}')
        if not np.all(np.isfinite(alpha)):
            raise InvalidInput(f'alpha must be finite, got {alpha.tolist()}')
        return alpha

    def zmp(self, alpha: ArrayLike) -> PiecewisePolynomial:
        """The trajectory :math:`p_0 + \\sum_i \\alpha_i u_i` for parameters ``alpha``."""
        out = self.offset
        for a, u in zip(self._alpha(alpha), self.bases):
            if a != 0.0:
                out = out + u * float(a)
        return out

    def fixing(self, index: int, value: float) -> 'ZmpFamily':
        """The family with parameter ``index`` fixed to ``value`` (moved into the offset)."""
        value = _finite('value', value)
        if not 0 <= index < self.size:
            raise InvalidInput(f'index {index} is outside 0..{self.size - 1}')
        bases = self.bases[:index] + self.bases[index + 1:]
        return ZmpFamily(self.offset + self.bases[index] * value, bases)

    def map(self, transform) -> 'ZmpFamily':
        """Apply a linear map of trajectories to the offset and every basis."""
        return ZmpFamily(transform(self.offset), tuple(transform(u) for u in self.bases))


# ------------------------------------------------------------------------- constraint rows
@dataclass(frozen=True)
class Constraint:
    """One row of :math:`C\\alpha = b`.

    Attributes:
        row: The coefficients, shape (q,).
        value: The right-hand side entry of :math:`b`.
        name: What the row asks for, for messages and reports.
    """

    row: np.ndarray
    value: float
    name: str


def _state(omega: float, t0: float, position: float, velocity: float):
    omega = check_omega(omega)
    t0 = _finite('t0', t0)
    position, velocity = check_state(position, velocity)
    return omega, t0, position, velocity


def boundedness_row(family: ZmpFamily, omega: float, t0: float, position: float,
                    velocity: float) -> Constraint:
    """Boundedness constraint (4)/(17) from the actual initial CoM state.

    .. math::

        \\sum_i \\alpha_i\\, x_u^*(t_0; u_i) = x_c(t_0) + \\frac{\\dot x_c(t_0)}{\\omega}
        - x_u^*(t_0; p_0)

    Args:
        family: The ZMP family (for swing compensation, the equivalent-ZMP family).
        omega: LIP natural frequency [1/s].
        t0: Time of the initial state [s].
        position: Actual CoM position :math:`x_c(t_0)` [m].
        velocity: Actual CoM velocity :math:`\\dot x_c(t_0)` [m/s].
    """
    omega, t0, position, velocity = _state(omega, t0, position, velocity)
    row = np.array([float(u.x_u_star(t0, omega)) for u in family.bases])
    value = position + velocity / omega - float(family.offset.x_u_star(t0, omega))
    return Constraint(row, value, 'boundedness')


def _final_coordinates(family: ZmpFamily, omega: float, t0: float, final_time: float):
    """Per basis and for the offset: (x_u^*(T), S(T; t0)) of the bounded solution."""
    if final_time < t0:
        raise InvalidInput(f'final time T={final_time} lies before the initial time t0={t0}')

    def pair(f: PiecewisePolynomial) -> tuple[float, float]:
        return (float(f.x_u_star(final_time, omega)),
                float(f.stable_convolution(t0, final_time, omega)))

    return pair(family.offset), [pair(u) for u in family.bases]


def final_velocity_row(family: ZmpFamily, omega: float, t0: float, position: float,
                       velocity: float, final_time: float, final_velocity: float) -> Constraint:
    """CoM velocity :math:`\\dot x_c(T) = v_T` of the bounded solution from the actual state.

    .. math::

        \\dot x_c(T) = \\frac{\\omega}{2}\\left(x_u^*(T; p) - e^{-\\omega(T - t_0)} x_s(t_0)
        - S(T; t_0, p)\\right)

    For step bases, :math:`t_0 = 0` and :math:`p_0 = 0`, half the sum of this row scaled by
    :math:`(2/\\omega) e^{\\omega T}` and the boundedness row is the paper's cosh row of III-B.

    Args:
        family: The ZMP family (for swing compensation, the equivalent-ZMP family).
        omega: LIP natural frequency [1/s].
        t0: Time of the initial state [s].
        position: Actual CoM position :math:`x_c(t_0)` [m].
        velocity: Actual CoM velocity :math:`\\dot x_c(t_0)` [m/s].
        final_time: :math:`T` [s], ``>= t0``.
        final_velocity: :math:`v_T` [m/s].
    """
    omega, t0, position, velocity = _state(omega, t0, position, velocity)
    final_time = _finite('final_time', final_time)
    final_velocity = _finite('final_velocity', final_velocity)
    (xu0, s0), pairs = _final_coordinates(family, omega, t0, final_time)
    x_s0 = position - velocity / omega
    decay = math.exp(-omega * (final_time - t0))
    row = np.array([0.5 * omega * (xu - s) for xu, s in pairs])
    value = final_velocity - 0.5 * omega * (xu0 - s0 - decay * x_s0)
    return Constraint(row, value, f'final velocity {final_velocity:g} m/s at T={final_time:g} s')


def final_position_row(family: ZmpFamily, omega: float, t0: float, position: float,
                       velocity: float, final_time: float, final_position: float) -> Constraint:
    """CoM position :math:`x_c(T) = x_T` of the bounded solution from the actual state.

    .. math::

        x_c(T) = \\frac12\\left(x_u^*(T; p) + e^{-\\omega(T - t_0)} x_s(t_0)
        + S(T; t_0, p)\\right)

    Args:
        family: The ZMP family (for swing compensation, the equivalent-ZMP family).
        omega: LIP natural frequency [1/s].
        t0: Time of the initial state [s].
        position: Actual CoM position :math:`x_c(t_0)` [m].
        velocity: Actual CoM velocity :math:`\\dot x_c(t_0)` [m/s].
        final_time: :math:`T` [s], ``>= t0``.
        final_position: :math:`x_T` [m].
    """
    omega, t0, position, velocity = _state(omega, t0, position, velocity)
    final_time = _finite('final_time', final_time)
    final_position = _finite('final_position', final_position)
    (xu0, s0), pairs = _final_coordinates(family, omega, t0, final_time)
    x_s0 = position - velocity / omega
    decay = math.exp(-omega * (final_time - t0))
    row = np.array([0.5 * (xu + s) for xu, s in pairs])
    value = final_position - 0.5 * (xu0 + s0 + decay * x_s0)
    return Constraint(row, value, f'final position {final_position:g} m at T={final_time:g} s')


def total_distance_row(family: ZmpFamily, distance: float) -> Constraint:
    """Total distance walked, :math:`p(\\infty) = L`.

    .. math:: p_0(\\infty) + \\sum_i \\alpha_i u_i(\\infty) = L

    Args:
        family: The desired (total) ZMP family; its last pieces must be constant.
        distance: :math:`L` [m], the final ZMP position.
    """
    distance = _finite('distance', distance)
    row = np.array([u.final_value for u in family.bases])
    return Constraint(row, distance - family.offset.final_value,
                      f'total distance {distance:g} m')


def fixed_step_row(size: int, index: int, value: float) -> Constraint:
    """A fixed step length :math:`\\alpha_j = a` [m] among ``size`` parameters."""
    if not 0 <= index < size:
        raise InvalidInput(f'step index {index} is outside 0..{size - 1}')
    row = np.zeros(size)
    row[index] = 1.0
    return Constraint(row, _finite('value', value), f'alpha[{index}] = {value:g}')


def stack(constraints: Sequence[Constraint]) -> tuple[np.ndarray, np.ndarray]:
    """Stack rows into :math:`(C, b)`, shapes (p, q) and (p,)."""
    if not constraints:
        raise InvalidInput('no constraints given')
    sizes = {c.row.size for c in constraints}
    if len(sizes) != 1:
        raise InvalidInput(f'constraint rows have different lengths {sorted(sizes)}')
    return (np.vstack([c.row for c in constraints]),
            np.array([c.value for c in constraints], dtype=float))


# ------------------------------------------------------------------- one variable step
def capture_point_step(position: float, velocity: float, omega: float) -> float:
    """Instantaneous capture point, eq. (14): the step length at :math:`t_1 = 0` [m].

    .. math:: \\alpha = x_c(0) + \\dot x_c(0)/\\omega
    """
    omega = check_omega(omega)
    position, velocity = check_state(position, velocity)
    return position + velocity / omega


def _remaining_dcm(omega, t0, position, velocity, others):
    value = position + velocity / omega
    if others is not None:
        value -= float(others.x_u_star(t0, omega))
    return value


def variable_step_length(basis: PiecewisePolynomial, omega: float, position: float,
                         velocity: float, t0: float = 0.0,
                         others: PiecewisePolynomial | None = None) -> float:
    """Length of the one free step that makes the CoM bounded, eq. (10)/(12).

    .. math::

        \\alpha = \\frac{x_c(t_0) + \\dot x_c(t_0)/\\omega - x_u^*(t_0; p_{others})}
        {x_u^*(t_0; u_b)}

    For the point-foot step at :math:`t_1` and :math:`t_0 = 0`, :math:`x_u^*(0; u_b) =
    e^{-\\omega t_1}` (11) and this is (12); with fixed later steps ``others`` it is the
    first-step-only design of III-A.2.

    Args:
        basis: Unit basis of the free step.
        omega: LIP natural frequency [1/s].
        position: Actual CoM position at ``t0`` [m].
        velocity: Actual CoM velocity at ``t0`` [m/s].
        t0: Time of the state [s].
        others: The fixed part of the ZMP (foothold before the step, the fixed steps).

    Raises:
        DesignError: the basis has no influence on the boundedness integral.
    """
    omega, t0, position, velocity = _state(omega, t0, position, velocity)
    weight = float(basis.x_u_star(t0, omega))
    rest = _remaining_dcm(omega, t0, position, velocity, others)
    if abs(weight) < 1e-300:
        raise DesignError('the free step has no effect on the boundedness constraint '
                          f'(x_u*(t0; u_b) = {weight:g})', residual=abs(rest))
    return rest / weight


@dataclass(frozen=True)
class StepTiming:
    """Result of the variable-duration design (13) and the capturability test (15).

    Attributes:
        capturable: Whether a step of the given length exists at some time ``>= t0``.
        ratio: :math:`\\rho`, the paper's :math:`\\frac1\\alpha(x_c(0) + \\dot x_c(0)/\\omega)`
            generalised to any basis and to fixed other steps; capturable iff
            :math:`0 < \\rho \\le 1` (and the step does not land after ``latest``).
        reason: Human-readable explanation (empty when capturable).
        step_time: New start of the basis (the touchdown of a point foot) [s], or None.
        delay: Shift of the basis from its nominal place [s], or None.
        basis: The shifted basis, or None.
    """

    capturable: bool
    ratio: float
    reason: str = ''
    step_time: float | None = None
    delay: float | None = None
    basis: PiecewisePolynomial | None = field(default=None, repr=False)


def variable_step_time(basis: PiecewisePolynomial, length: float, omega: float,
                       position: float, velocity: float, t0: float = 0.0,
                       others: PiecewisePolynomial | None = None,
                       latest: float | None = None) -> StepTiming:
    """Time of one step of fixed length that makes the CoM bounded, eq. (13) and (15).

    The basis is moved as a whole (start :math:`s`); with :math:`g` the same basis starting
    at :math:`t_0`, the shifting property of footnote 2 gives
    :math:`x_u^*(t_0; g(t - (s - t_0))) = e^{-\\omega (s - t_0)} x_u^*(t_0; g)`, so

    .. math::

        \\rho = \\frac{x_c(t_0) + \\dot x_c(t_0)/\\omega - x_u^*(t_0; p_{others})}
        {\\alpha\\, x_u^*(t_0; g)}, \\qquad s = t_0 - \\frac{1}{\\omega}\\ln\\rho,

    which for a point foot at :math:`t_0 = 0` is (13); a solution with :math:`s \\ge t_0`
    exists iff :math:`0 < \\rho \\le 1` (15).

    Args:
        basis: Unit basis of the step at its nominal time; it must be 0 before its first
            break.
        length: Fixed step length :math:`\\alpha` [m].
        omega: LIP natural frequency [1/s].
        position: Actual CoM position at ``t0`` [m].
        velocity: Actual CoM velocity at ``t0`` [m/s].
        t0: Time of the state [s].
        others: The fixed rest of the ZMP.
        latest: Latest admissible start [s] (e.g. the next step's time), or None.

    Returns:
        A :class:`StepTiming`; never raises for a non-capturable state.
    """
    omega, t0, position, velocity = _state(omega, t0, position, velocity)
    length = _finite('length', length)
    if basis.before != 0.0:
        raise InvalidInput('a time-variable basis must be 0 before its first break')
    start = float(basis.breaks[0])
    at_t0 = basis.shifted(t0 - start)
    weight = length * float(at_t0.x_u_star(t0, omega))
    rest = _remaining_dcm(omega, t0, position, velocity, others)
    if weight == 0.0:
        if rest == 0.0:
            return StepTiming(True, 0.0, 'already bounded: no step is needed at any time')
        return StepTiming(False, math.copysign(math.inf, rest) if length else math.nan,
                          'a step of zero length cannot absorb the initial state')
    ratio = rest / weight
    if ratio <= 0.0:
        if rest == 0.0:
            why = 'the CoM is already bounded without this step (rho = 0): never step'
        else:
            why = (f'rho = {ratio:.6g} <= 0: the step must go the other way '
                   f'(the remaining capture point has the opposite sign to the step)')
        return StepTiming(False, ratio, why)
    if ratio > 1.0:
        return StepTiming(False, ratio,
                          f'rho = {ratio:.6g} > 1: a step of {length:g} m is too short for '
                          'this state at any time (no 1-step capturability, eq. (15))')
    delay_from_t0 = -math.log(ratio) / omega
    step_time = t0 + delay_from_t0
    if latest is not None and step_time > latest:
        return StepTiming(False, ratio,
                          f'the step would start at {step_time:.6g} s, after the latest '
                          f'admissible time {latest:g} s')
    return StepTiming(True, ratio, '', step_time, step_time - start,
                      basis.shifted(step_time - start))


# ----------------------------------------------------------------------------- solving
@dataclass(frozen=True)
class DesignResult:
    """Solution of :math:`C\\alpha = b`.

    Attributes:
        alpha: The design parameters, shape (q,).
        residual: :math:`\\|C\\alpha - b\\|_2`.
        rank: Numerical rank of :math:`C`.
        nullspace_dim: :math:`q - \\mathrm{rank}(C)`, the spare degrees of freedom.
        method: ``'solve'``, ``'pseudoinverse'``, ``'nullspace'``, ``'cost'`` or ``'bounded'``.
        active_lower, active_upper: Indices of parameters held at a bound.
    """

    alpha: np.ndarray
    residual: float
    rank: int
    nullspace_dim: int
    method: str
    active_lower: tuple[int, ...] = ()
    active_upper: tuple[int, ...] = ()


def _rank_and_null(C: np.ndarray) -> tuple[int, np.ndarray]:
    """Numerical rank and an orthonormal basis (q, q - r) of the null space of C."""
    q = C.shape[1]
    _, s, vt = np.linalg.svd(C)
    tol = max(C.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)
    rank = int(np.sum(s > tol))
    return rank, vt[rank:].T.reshape(q, q - rank)


def paper_nullspace_vectors(C: np.ndarray) -> np.ndarray:
    """Null-space directions in the normalisation of Section IV-B, shape (q, q - r).

    For a one-dimensional null space the vector :math:`n` with last entry :math:`-1`,
    divided by :math:`\\|n\\|^2`, so that :math:`\\alpha = C^+ b + k\\, n/\\|n\\|^2` is the
    paper's two-step family: with :math:`C \\propto [1,\\ e^{-\\omega\\Delta_{21}}]`,
    :math:`n/\\|n\\|^2 = [e^{-\\omega\\Delta_{21}},\\ -1]/(1 + e^{-2\\omega\\Delta_{21}})`.
    For a larger null space (or a null vector ending in 0) the orthonormal SVD basis.
    """
    C = np.atleast_2d(np.asarray(C, dtype=float))
    _, null = _rank_and_null(C)
    if null.shape[1] == 1 and abs(null[-1, 0]) > 1e-12:
        n = -null[:, 0] / null[-1, 0]
        return (n / float(n @ n))[:, None]
    return null


def _check_system(C: ArrayLike, b: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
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
    if value is None:
        return np.full(size, default)
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(size, float(arr))
    if arr.shape != (size,):
        raise InvalidInput(f'{name} must have {size} entries, got shape {arr.shape}')
    return arr


def _weight_matrix(weights, size: int) -> np.ndarray:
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


def solve_design(C: ArrayLike, b: ArrayLike, *, v: ArrayLike | None = None,
                 k: ArrayLike | None = None, weights: ArrayLike | None = None,
                 reference: ArrayLike | None = None, lower: ArrayLike | None = None,
                 upper: ArrayLike | None = None, tol: float = RESIDUAL_TOL) -> DesignResult:
    """Solve :math:`C\\alpha = b` exactly, using spare degrees of freedom as asked.

    - Full column rank: the unique solution (``'solve'``).
    - Underdetermined (19): the general solution (20)

      .. math:: \\alpha = C^+ b + (I - C^+ C) v

      with ``v`` given (``'nullspace'``), or with the kernel coordinates ``k`` of IV-B
      (:func:`paper_nullspace_vectors`), or with ``v`` chosen to minimise
      :math:`\\|W(\\alpha - \\alpha_{ref})\\|^2` in closed form (``'cost'``):
      :math:`\\alpha = C^+ b - N (WN)^+ W (C^+ b - \\alpha_{ref})`, :math:`N` an orthonormal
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
        reference: :math:`\\alpha_{ref}`, shape (q,) (default 0).
        lower: Lower bounds on :math:`\\alpha` [m] (scalar or (q,); None for none).
        upper: Upper bounds on :math:`\\alpha` [m] (scalar or (q,); None for none).
        tol: Largest accepted :math:`\\|C\\alpha - b\\|` [m], relative to
            :math:`\\max(1, \\|b\\|)`.

    Raises:
        DesignError: a square singular system, an inconsistent one (least-squares residual
            above ``tol``) or infeasible bounds; it carries the residual and the
            least-squares (or best bounded) :math:`\\alpha`.
        InvalidInput: malformed arrays, or ``v``/``k`` together with a cost.
    """
    C, b = _check_system(C, b)
    p, q = C.shape
    rank, null = _rank_and_null(C)
    dim = q - rank
    pinv = np.linalg.pinv(C)
    alpha_ls = pinv @ b
    residual_ls = float(np.linalg.norm(C @ alpha_ls - b))
    scale = max(1.0, float(np.linalg.norm(b)))
    details = {'rank': rank, 'shape': (p, q)}
    if p == q and rank < q:
        raise DesignError(f'the {p}x{q} constraint matrix is singular (rank {rank}); '
                          f'least-squares residual {residual_ls:.3g}',
                          residual=residual_ls, alpha=alpha_ls, details=details)
    if residual_ls > tol * scale:
        raise DesignError(f'the constraints are inconsistent (rank {rank} < {p} rows): '
                          f'least-squares residual {residual_ls:.3g}',
                          residual=residual_ls, alpha=alpha_ls, details=details)
    if sum(x is not None for x in (v, k)) + (weights is not None or reference is not None) > 1:
        raise InvalidInput('give at most one of v, k, or a cost (weights/reference)')

    method = 'solve' if dim == 0 else 'pseudoinverse'
    alpha = alpha_ls
    if v is not None:
        v = _vector('v', v, q, 0.0)
        alpha = alpha_ls + (np.eye(q) - pinv @ C) @ v
        method = 'nullspace'
    elif k is not None:
        if dim == 0:
            raise InvalidInput('k given but the constraints leave no spare degree of freedom')
        directions = paper_nullspace_vectors(C)
        k = _vector('k', k, dim, 0.0)
        alpha = alpha_ls + directions @ k
        method = 'nullspace'
    W = _weight_matrix(weights, q)
    ref = _vector('reference', reference, q, 0.0)
    if (weights is not None or reference is not None) and dim > 0:
        wn = W @ null
        alpha = alpha_ls - null @ (np.linalg.pinv(wn) @ (W @ (alpha_ls - ref)))
        method = 'cost'

    if lower is None and upper is None:
        return DesignResult(alpha, float(np.linalg.norm(C @ alpha - b)), rank, dim, method)

    lo = _vector('lower', lower, q, -np.inf)
    hi = _vector('upper', upper, q, np.inf)
    if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
        raise InvalidInput(f'bounds must satisfy lower <= upper, got {lo.tolist()} and '
                           f'{hi.tolist()}')
    if weights is None and reference is None:
        ref = alpha  # the unbounded choice (pseudoinverse, v or k)
    H = W.T @ W
    g = -H @ ref
    start = _feasible_point(C, b, lo, hi, tol * scale)
    x, act_lo, act_hi = _active_set_qp(H, g, C, b, lo, hi, start)
    return DesignResult(x, float(np.linalg.norm(C @ x - b)), rank, dim, 'bounded',
                        act_lo, act_hi)


def _feasible_point(C, b, lo, hi, tol) -> np.ndarray:
    """A point with C x = b inside the bounds, or DesignError with the best residual."""
    from scipy.optimize import linprog, lsq_linear

    q = C.shape[1]
    bounds = [(None if not np.isfinite(a) else a, None if not np.isfinite(z) else z)
              for a, z in zip(lo, hi)]
    res = linprog(np.zeros(q), A_eq=C, b_eq=b, bounds=bounds, method='highs')
    if res.status == 0 and res.x is not None:
        x = np.clip(res.x, lo, hi)
        # Polish onto C x = b while keeping the bounds (linprog's tolerance is ~1e-9).
        if np.linalg.norm(C @ x - b) <= tol:
            return x
        free = (x > lo + 1e-12) & (x < hi - 1e-12)
        if np.any(free):
            dx = np.linalg.lstsq(C[:, free], b - C @ x, rcond=None)[0]
            y = x.copy()
            y[free] += dx
            if np.all(y >= lo) and np.all(y <= hi) and np.linalg.norm(C @ y - b) <= tol:
                return y
    best = lsq_linear(C, b, bounds=(lo, hi), method='bvls')
    residual = float(np.linalg.norm(C @ best.x - b))
    if residual <= tol:
        return np.clip(best.x, lo, hi)
    raise DesignError(f'no step lengths within the bounds satisfy the constraints: best '
                      f'residual {residual:.3g}', residual=residual, alpha=best.x,
                      details={'lower': lo.tolist(), 'upper': hi.tolist()})


def _active_set_qp(H, g, C, b, lo, hi, x):
    """Primal active-set method for min 1/2 x'Hx + g'x s.t. Cx = b, lo <= x <= hi.

    ``x`` must be feasible; H positive definite. Returns (x, active_lower, active_upper).
    """
    q = x.size
    # Working set: +1 held at lower bound, -1 at upper bound, 0 free.
    work = np.zeros(q, dtype=int)
    work[np.isclose(x, lo, rtol=0.0, atol=1e-12)] = 1
    work[(work == 0) & np.isclose(x, hi, rtol=0.0, atol=1e-12)] = -1
    x = np.where(work == 1, lo, np.where(work == -1, hi, x))
    for _ in range(50 * (q + 1)):
        free = work == 0
        target = x.copy()
        if np.any(free):
            Hf = H[np.ix_(free, free)]
            Cf = C[:, free]
            rhs_g = g[free] + H[np.ix_(free, ~free)] @ x[~free]
            rhs_b = b - C[:, ~free] @ x[~free]
            m = Cf.shape[0]
            kkt = np.block([[Hf, Cf.T], [Cf, np.zeros((m, m))]])
            sol = np.linalg.lstsq(kkt, np.concatenate([-rhs_g, rhs_b]), rcond=None)[0]
            target[free] = sol[:free.sum()]
        step = target - x
        if np.linalg.norm(step) <= 1e-13 * (1.0 + np.linalg.norm(x)):
            # Multipliers: H x + g = C' mu + sum_j lambda_j s_j e_j, lambda >= 0 at optimum.
            grad = H @ x + g
            held = np.flatnonzero(work != 0)
            if held.size == 0:
                break
            E = np.zeros((q, held.size))
            E[held, np.arange(held.size)] = work[held]
            mult = np.linalg.lstsq(np.hstack([C.T, E]), grad, rcond=None)[0][C.shape[0]:]
            worst = int(np.argmin(mult))
            if mult[worst] >= -1e-12 * (1.0 + np.abs(grad).max()):
                break
            work[held[worst]] = 0
            continue
        # Longest feasible step along `step` (ratio test on the free variables).
        t, block = 1.0, None
        for j in np.flatnonzero(free):
            if step[j] < 0.0 and np.isfinite(lo[j]):
                tj = (lo[j] - x[j]) / step[j]
                if tj < t:
                    t, block = tj, (j, 1)
            elif step[j] > 0.0 and np.isfinite(hi[j]):
                tj = (hi[j] - x[j]) / step[j]
                if tj < t:
                    t, block = tj, (j, -1)
        x = x + max(t, 0.0) * step
        if block is not None:
            j, side = block
            work[j] = side
            x[j] = lo[j] if side == 1 else hi[j]
    else:  # pragma: no cover - cycling guard
        raise DesignError('the bounded design did not converge', residual=float(
            np.linalg.norm(C @ x - b)), alpha=x)
    return (x, tuple(int(i) for i in np.flatnonzero(work == 1)),
            tuple(int(i) for i in np.flatnonzero(work == -1)))


# ------------------------------------------------------------------------------ a design
@dataclass(frozen=True)
class Design:
    """A solved design: the ZMP, the bounded CoM from the actual initial state.

    Attributes:
        omega: LIP natural frequency [1/s].
        family: The family the LIP is driven by (the equivalent ZMP with a swing leg).
        alpha: The design parameters.
        zmp: The ZMP driving the CoM, :math:`p_0 + \\sum_i \\alpha_i u_i` [m].
        com: The CoM motion from the initial state.
        result: The :class:`DesignResult` (residual, rank, null-space dimension).
        C, b: The system that was solved.
        names: One label per row.
    """

    omega: float
    family: ZmpFamily
    alpha: np.ndarray
    zmp: PiecewisePolynomial
    com: LipTrajectory
    result: DesignResult
    C: np.ndarray
    b: np.ndarray
    names: tuple[str, ...]


def design(family: ZmpFamily, constraints: Sequence[Constraint], omega: float, t0: float,
           position: float, velocity: float, **solve_options) -> Design:
    """Stack ``constraints``, solve them (:func:`solve_design`) and build the CoM motion.

    ``solve_options`` are passed to :func:`solve_design`.
    """
    C, b = stack(constraints)
    if C.shape[1] != family.size:
        raise InvalidInput(f'constraint rows have {C.shape[1]} entries for a family of '
                           f'{family.size} parameters')
    result = solve_design(C, b, **solve_options)
    zmp = family.zmp(result.alpha)
    com = LipTrajectory(omega, zmp, t0, position, velocity)
    return Design(float(omega), family, result.alpha, zmp, com, result, C, b,
                  tuple(c.name for c in constraints))
