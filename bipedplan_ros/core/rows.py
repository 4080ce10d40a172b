# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""The rows of the design system :math:`C\alpha = b` (Section III of the paper).

Every specification the paper uses is linear in the parameters :math:`\alpha` of a
:class:`~bipedplan_ros.core.family.ZmpFamily`, so it becomes one row, built from the exact
integrals of :mod:`bipedplan_ros.core.basis` for any basis:

- boundedness (4)/(17) from the actual initial state :math:`(x_0, \dot x_0)` at
  :math:`t_0`: :math:`\sum_i \alpha_i x_u^*(t_0; u_i) = x_0 + \dot x_0/\omega -
  x_u^*(t_0; p_0)`;
- CoM velocity or position at a final time :math:`T` (for the bounded solution
  :math:`x_u(T) = x_u^*(T; p)` and
  :math:`x_s(T) = e^{-\omega(T - t_0)} x_s(t_0) + S(T; t_0, p)`);
- total distance :math:`p(\infty) = L` and fixed step lengths :math:`\alpha_j = a`.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Sequence

import numpy as np

from .basis import PiecewisePolynomial
from .checks import check_finite, check_initial_state
from .family import ZmpFamily
from ..exceptions import InvalidInput


@dataclass(frozen=True)
class Constraint:
    r"""One row of :math:`C\alpha = b`.

    Attributes:
        row: The coefficients, shape (q,).
        value: The right-hand side entry of :math:`b`.
        name: What the row asks for, for messages and reports.
    """

    row: np.ndarray
    value: float
    name: str


def boundedness_row(family: ZmpFamily, omega: float, t0: float, position: float,
                    velocity: float) -> Constraint:
    r"""Boundedness constraint (4)/(17) from the actual initial CoM state.

    .. math::

        \sum_i \alpha_i\, x_u^*(t_0; u_i) = x_c(t_0) + \frac{\dot x_c(t_0)}{\omega}
        - x_u^*(t_0; p_0)

    Args:
        family: The ZMP family (for swing compensation, the equivalent-ZMP family).
        omega: LIP natural frequency [1/s].
        t0: Time of the initial state [s].
        position: Actual CoM position :math:`x_c(t_0)` [m].
        velocity: Actual CoM velocity :math:`\dot x_c(t_0)` [m/s].
    """
    omega, t0, position, velocity = check_initial_state(omega, t0, position, velocity)
    row = np.array([float(u.x_u_star(t0, omega)) for u in family.bases])
    value = position + velocity / omega - float(family.offset.x_u_star(t0, omega))
    return Constraint(row, value, 'boundedness')


@dataclass(frozen=True)
class _FinalCoordinates:
    """What a final-time row needs of the bounded solution at :math:`T` (checked inputs)."""

    omega: float                                # [1/s]
    final_time: float                           # T [s]
    target: float                               # the asked value at T
    free: float                                 # e^{-omega (T - t0)} x_s(t0) [m]
    offset: tuple[float, float]                 # (x_u^*(T), S(T; t0)) of p_0 [m]
    pairs: list[tuple[float, float]]            # the same for every basis


def _final_coordinates(family: ZmpFamily, omega: float, t0: float, position: float,
                       velocity: float, final_time: float, name: str,
                       target: float) -> _FinalCoordinates:
    """Per basis and for the offset: (x_u^*(T), S(T; t0)) of the bounded solution."""
    omega, t0, position, velocity = check_initial_state(omega, t0, position, velocity)
    final_time = check_finite('final_time', final_time)
    target = check_finite(name, target)
    if final_time < t0:
        raise InvalidInput(f'final time T={final_time} lies before the initial time t0={t0}')

    def pair(f: PiecewisePolynomial) -> tuple[float, float]:
        return (float(f.x_u_star(final_time, omega)),
                float(f.stable_convolution(t0, final_time, omega)))

    x_s0 = position - velocity / omega
    free = math.exp(-omega * (final_time - t0)) * x_s0
    return _FinalCoordinates(omega, final_time, target, free, pair(family.offset),
                             [pair(u) for u in family.bases])


def final_velocity_row(family: ZmpFamily, omega: float, t0: float, position: float,
                       velocity: float, final_time: float, final_velocity: float) -> Constraint:
    r"""CoM velocity :math:`\dot x_c(T) = v_T` of the bounded solution from the actual state.

    .. math::

        \dot x_c(T) = \frac{\omega}{2}\left(x_u^*(T; p) - e^{-\omega(T - t_0)} x_s(t_0)
        - S(T; t_0, p)\right)

    For step bases, :math:`t_0 = 0` and :math:`p_0 = 0`, half the sum of this row scaled by
    :math:`(2/\omega) e^{\omega T}` and the boundedness row is the paper's cosh row of III-B.

    Args:
        family: The ZMP family, as for :func:`boundedness_row`.
        omega: LIP natural frequency [1/s].
        t0: Time of the actual state [s].
        position: Actual CoM position :math:`x_c(t_0)` [m].
        velocity: Actual CoM velocity :math:`\dot x_c(t_0)` [m/s].
        final_time: :math:`T` [s], ``>= t0``.
        final_velocity: :math:`v_T` [m/s].
    """
    at = _final_coordinates(family, omega, t0, position, velocity, final_time,
                            'final_velocity', final_velocity)
    (xu0, s0), half_omega = at.offset, 0.5 * at.omega
    row = np.array([half_omega * (xu - s) for xu, s in at.pairs])
    value = at.target - half_omega * (xu0 - s0 - at.free)
    return Constraint(row, value, f'final velocity {at.target:g} m/s at T={at.final_time:g} s')


def final_position_row(family: ZmpFamily, omega: float, t0: float, position: float,
                       velocity: float, final_time: float, final_position: float) -> Constraint:
    r"""CoM position :math:`x_c(T) = x_T` of the bounded solution from the actual state.

    .. math::

        x_c(T) = \frac12\left(x_u^*(T; p) + e^{-\omega(T - t_0)} x_s(t_0)
        + S(T; t_0, p)\right)

    The arguments are those of :func:`final_velocity_row`, with ``final_position``
    :math:`x_T` [m] for ``final_velocity``.
    """
    at = _final_coordinates(family, omega, t0, position, velocity, final_time,
                            'final_position', final_position)
    xu0, s0 = at.offset
    row = np.array([0.5 * (xu + s) for xu, s in at.pairs])
    value = at.target - 0.5 * (xu0 + s0 + at.free)
    return Constraint(row, value, f'final position {at.target:g} m at T={at.final_time:g} s')


def total_distance_row(family: ZmpFamily, distance: float) -> Constraint:
    r"""Total distance walked, :math:`p(\infty) = L`.

    .. math:: p_0(\infty) + \sum_i \alpha_i u_i(\infty) = L

    Args:
        family: The desired (total) ZMP family; its last pieces must be constant.
        distance: :math:`L` [m], the final ZMP position.
    """
    distance = check_finite('distance', distance)
    row = np.array([u.final_value for u in family.bases])
    return Constraint(row, distance - family.offset.final_value,
                      f'total distance {distance:g} m')


def fixed_step_row(size: int, index: int, value: float) -> Constraint:
    r"""A fixed step length :math:`\alpha_j = a` [m] among ``size`` parameters."""
    if not 0 <= index < size:
        raise InvalidInput(f'step index {index} is outside 0..{size - 1}')
    row = np.zeros(size)
    row[index] = 1.0
    return Constraint(row, check_finite('value', value), f'alpha[{index}] = {value:g}')


def stack(constraints: Sequence[Constraint]) -> tuple[np.ndarray, np.ndarray]:
    """Stack rows into :math:`(C, b)`, shapes (p, q) and (p,)."""
    if not constraints:
        raise InvalidInput('no constraints given')
    sizes = {c.row.size for c in constraints}
    if len(sizes) != 1:
        raise InvalidInput(f'constraint rows have different lengths {sorted(sizes)}')
    return (np.vstack([c.row for c in constraints]),
            np.array([c.value for c in constraints], dtype=float))
