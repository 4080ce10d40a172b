# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""One variable step: the closed forms (10)-(15) of Section III-A.

A single free step either has a free length (10)/(12) -- :func:`variable_step_length`, or at
:math:`t_1 = 0` the capture point (14), :func:`capture_point_step` -- or a fixed length and
a free time (13) with the capturability test (15), :func:`variable_step_time`. Other steps
may be fixed around it (the first-step-only design of III-A.2).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

from .basis import PiecewisePolynomial
from .checks import check_finite, check_initial_state, check_omega, check_state
from .constants import MAX_POSITION
from ..exceptions import DesignError, InvalidInput

#: A remaining capture point this small [m] (relative to max(1, |position|)) is nothing to
#: capture: the CoM is bounded without the step, so no step is needed.
NOTHING_TO_CAPTURE = 1e-12


def capture_point_step(position: float, velocity: float, omega: float) -> float:
    r"""Instantaneous capture point, eq. (14): the step length at :math:`t_1 = 0` [m].

    .. math:: \alpha = x_c(0) + \dot x_c(0)/\omega
    """
    omega = check_omega(omega)
    position, velocity = check_state(position, velocity)
    return position + velocity / omega


def _remaining_dcm(omega: float, t0: float, position: float, velocity: float,
                   others: PiecewisePolynomial | None) -> float:
    """The capture point at ``t0`` minus the share of the fixed ZMP ``others`` [m]."""
    value = position + velocity / omega
    if others is not None:
        value -= float(others.x_u_star(t0, omega))
    return value


def variable_step_length(basis: PiecewisePolynomial, omega: float, position: float,
                         velocity: float, t0: float = 0.0,
                         others: PiecewisePolynomial | None = None) -> float:
    r"""Length of the one free step that makes the CoM bounded, eq. (10)/(12).

    .. math::

        \alpha = \frac{x_c(t_0) + \dot x_c(t_0)/\omega - x_u^*(t_0; p_{others})}
        {x_u^*(t_0; u_b)}

    For the point-foot step at :math:`t_1` and :math:`t_0 = 0`, :math:`x_u^*(0; u_b) =
    e^{-\omega t_1}` (11) and this is (12); with fixed later steps ``others`` it is the
    first-step-only design of III-A.2.

    Args:
        basis: Unit basis of the free step.
        omega: LIP natural frequency [1/s].
        position: Actual CoM position at ``t0`` [m].
        velocity: Actual CoM velocity at ``t0`` [m/s].
        t0: Time of the state [s].
        others: The fixed part of the ZMP (foothold before the step, the fixed steps).

    Raises:
        DesignError: the basis has no influence on the boundedness integral, or so little
            (a step long after ``t0``) that the length would exceed ``MAX_POSITION``.
    """
    omega, t0, position, velocity = check_initial_state(omega, t0, position, velocity)
    weight = float(basis.x_u_star(t0, omega))
    rest = _remaining_dcm(omega, t0, position, velocity, others)
    if abs(weight) < 1e-300:
        raise DesignError('the free step has no effect on the boundedness constraint '
                          f'(x_u*(t0; u_b) = {weight:g})', residual=abs(rest))
    if abs(rest) > MAX_POSITION * abs(weight):
        raise DesignError('the free step has almost no effect on the boundedness constraint '
                          f'(x_u*(t0; u_b) = {weight:.3g}): it would need a length of '
                          f'{rest / weight:.3g} m', residual=abs(rest))
    return rest / weight


@dataclass(frozen=True)
class StepTiming:
    r"""Result of the variable-duration design (13) and the capturability test (15).

    Attributes:
        capturable: Whether the CoM ends bounded: a step of the given length exists at some
            time ``>= t0``, or no step is needed (nothing to capture, :math:`\rho = 0`).
        ratio: :math:`\rho`, the paper's :math:`\frac1\alpha(x_c(0) + \dot x_c(0)/\omega)`
            generalised to any basis and to fixed other steps; capturable iff
            :math:`0 < \rho \le 1` (and the step does not land after ``latest``), or the
            remaining capture point is 0 (within :data:`NOTHING_TO_CAPTURE`).
        reason: Human-readable explanation (empty when a step time is found; when no step is
            needed it says so).
        step_time: New start of the basis (the touchdown of a point foot) [s], or None
            (not capturable, or no step needed).
        delay: Shift of the basis from its nominal place [s], or None.
        basis: The shifted basis, or None.
    """

    capturable: bool
    ratio: float
    reason: str = ''
    step_time: float | None = None
    delay: float | None = None
    basis: PiecewisePolynomial | None = field(default=None, repr=False)


def _not_capturable(ratio: float, length: float) -> str:
    r"""Why :math:`\rho` fails the one-step test (15) at any time, or '' if it passes."""
    if ratio <= 0.0:
        return (f'rho = {ratio:.6g} <= 0: the step must go the other way '
                f'(the remaining capture point has the opposite sign to the step)')
    if ratio > 1.0:
        return (f'rho = {ratio:.6g} > 1: a step of {length:g} m is too short for '
                'this state at any time (no 1-step capturability, eq. (15))')
    return ''


def _timing_without_step_time(rest: float, weight: float, length: float,
                              position: float) -> StepTiming | None:
    r"""The outcome when no step time is to be solved for, or None when one is.

    Nothing to capture (``rest`` is 0 within :data:`NOTHING_TO_CAPTURE`) needs no step. A
    step with no weight in the boundedness integral (a zero length, or a basis so late that
    its weight underflows) cannot absorb the state: :math:`\rho` is infinite, or undefined
    for a zero length.
    """
    if abs(rest) <= NOTHING_TO_CAPTURE * max(1.0, abs(position)):
        return StepTiming(True, rest / weight if weight else 0.0,
                          'no step is needed: the CoM is already bounded without it '
                          f'(remaining capture point {rest:.3g} m, nothing to capture)')
    if weight == 0.0:
        return StepTiming(False, math.copysign(math.inf, rest) if length else math.nan,
                          'a step of zero length cannot absorb the initial state')
    return None


def variable_step_time(basis: PiecewisePolynomial, length: float, omega: float,
                       position: float, velocity: float, t0: float = 0.0,
                       others: PiecewisePolynomial | None = None,
                       latest: float | None = None) -> StepTiming:
    r"""Time of one step of fixed length that makes the CoM bounded, eq. (13) and (15).

    The basis is moved as a whole (start :math:`s`); with :math:`g` the same basis starting
    at :math:`t_0`, the shifting property of footnote 2 gives
    :math:`x_u^*(t_0; g(t - (s - t_0))) = e^{-\omega (s - t_0)} x_u^*(t_0; g)`, so

    .. math::

        \rho = \frac{x_c(t_0) + \dot x_c(t_0)/\omega - x_u^*(t_0; p_{others})}
        {\alpha\, x_u^*(t_0; g)}, \qquad s = t_0 - \frac{1}{\omega}\ln\rho,

    which for a point foot at :math:`t_0 = 0` is (13); a solution with :math:`s \ge t_0`
    exists iff :math:`0 < \rho \le 1` (15).

    Args:
        basis: Unit basis of the step at its nominal time; it must be 0 before its first
            break.
        length: Fixed step length :math:`\alpha` [m].
        omega: LIP natural frequency [1/s].
        position: Actual CoM position at ``t0`` [m].
        velocity: Actual CoM velocity at ``t0`` [m/s].
        t0: Time of the state [s].
        others: The fixed rest of the ZMP.
        latest: Latest admissible start [s] (e.g. the next step's time), or None.

    Returns:
        A :class:`StepTiming`; never raises for a non-capturable state. With nothing to
        capture (the remaining capture point is 0, e.g. standing still over the fixed ZMP)
        it is capturable with no step time: the step is not needed, and taking it at any
        time would make the CoM unbounded.
    """
    omega, t0, position, velocity = check_initial_state(omega, t0, position, velocity)
    length = check_finite('length', length)
    if basis.before != 0.0:
        raise InvalidInput('a time-variable basis must be 0 before its first break')
    start = float(basis.breaks[0])
    at_t0 = basis.shifted(t0 - start)
    weight = length * float(at_t0.x_u_star(t0, omega))
    rest = _remaining_dcm(omega, t0, position, velocity, others)
    without_time = _timing_without_step_time(rest, weight, length, position)
    if without_time is not None:
        return without_time
    ratio = rest / weight
    why = _not_capturable(ratio, length)
    if why:
        return StepTiming(False, ratio, why)
    delay_from_t0 = -math.log(ratio) / omega
    step_time = t0 + delay_from_t0
    if latest is not None and step_time > latest:
        return StepTiming(False, ratio,
                          f'the step would start at {step_time:.6g} s, after the latest '
                          f'admissible time {latest:g} s')
    return StepTiming(True, ratio, '', step_time, step_time - start,
                      basis.shifted(step_time - start))
