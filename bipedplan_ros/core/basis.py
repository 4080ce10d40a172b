# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The ZMP and swing-foot bases of the paper, as piecewise polynomials.

The Heaviside step (point feet), the constant/cubic/constant transition of Fig. 1, the
rest-to-rest quintic swing of Fig. 5 and eq. (24) and the swing heights; each transition's
local-time coefficients are defined once (:func:`cubic_coefficients`,
:func:`quintic_coefficients`, :func:`bump_coefficients`). The bases are
:class:`~bipedplan_ros.core.polynomial.PiecewisePolynomial` objects, whose exact
exponential integrals give the LIP's motion in closed form.
"""

from __future__ import annotations

import math

import numpy as np

from .checks import check_finite
# The polynomial type lives in core.polynomial; importable here too.
from .polynomial import ArrayLike as ArrayLike
from .polynomial import PiecewisePolynomial as PiecewisePolynomial
from ..exceptions import InvalidInput


# ---------------------------------------------------------- the transition polynomials
# The one definition of each transition shape: the bases below are built from them, and so
# should anything else that needs these polynomials (the planner's horizon, the kernels).
def _duration(name: str, value: float) -> float:
    """``value`` as a float, or InvalidInput if it is not positive and finite."""
    d = check_finite(name, value)
    if d <= 0.0:
        raise InvalidInput(f'{name} must be > 0, got {value!r}')
    return d


def cubic_coefficients(window: float) -> np.ndarray:
    r"""Ascending coefficients of the cubic ZMP transition of Fig. 1 in local time.

    .. math:: u(s) = \frac{3 s^2}{d^2} - \frac{2 s^3}{d^3}, \qquad 0 \le s \le d

    rises from 0 to 1 over the double-support window with zero slope at both ends.

    Args:
        window: Window length :math:`d` [s], > 0.

    Returns:
        ``[0, 0, 3/d^2, -2/d^3]``, shape (4,).

    Raises:
        InvalidInput: a non-positive or non-finite length.
    """
    d = _duration('window', window)
    return np.array([0.0, 0.0, 3.0 / d**2, -2.0 / d**3])


def quintic_coefficients(duration: float) -> np.ndarray:
    r"""Ascending coefficients of the rest-to-rest swing quintic of Fig. 5 and eq. (24).

    .. math:: q(s) = 10 \frac{s^3}{d^3} - 15 \frac{s^4}{d^4} + 6 \frac{s^5}{d^5},
              \qquad 0 \le s \le d

    goes from 0 to 1 with zero velocity and acceleration at both ends.

    Args:
        duration: Swing duration :math:`d` [s], > 0.

    Returns:
        ``[0, 0, 0, 10/d^3, -15/d^4, 6/d^5]``, shape (6,).

    Raises:
        InvalidInput: a non-positive or non-finite duration.
    """
    d = _duration('duration', duration)
    return np.array([0.0, 0.0, 0.0, 10.0 / d**3, -15.0 / d**4, 6.0 / d**5])


def bump_coefficients(duration: float, apex: float) -> np.ndarray:
    r"""Ascending coefficients of the smooth swing height in local time.

    .. math:: z(s) = 16 h \frac{s^2}{d^2}\left(1 - \frac{s}{d}\right)^2,
              \qquad 0 \le s \le d

    is 0 with zero velocity at both ends and :math:`h` midway.

    Args:
        duration: Swing duration :math:`d` [s], > 0.
        apex: Height :math:`h` at mid-swing [m].

    Returns:
        ``16 h [0, 0, 1/d^2, -2/d^3, 1/d^4]``, shape (5,).

    Raises:
        InvalidInput: a non-positive duration, or a non-finite duration or apex.
    """
    d = _duration('duration', duration)
    h = 16.0 * check_finite('apex', apex)
    return np.array([0.0, 0.0, h / d**2, -2.0 * h / d**3, h / d**4])


# ---------------------------------------------------------------------------- the bases
def step_basis(t_step: float) -> PiecewisePolynomial:
    """Heaviside unit step :math:`u_{step}(t - t_{step})` (point feet)."""
    return PiecewisePolynomial([check_finite('t_step', t_step)], [[1.0]], before=0.0)


def cubic_basis(ds_start: float, ds_end: float, step_start: float | None = None,
                step_end: float | None = None) -> PiecewisePolynomial:
    """Constant/cubic/constant unit basis of Fig. 1.

    0 before ``ds_start``, :math:`3s^2 - 2s^3` with :math:`s = (t - t_a)/(t_b - t_a)` over the
    double-support window ``[ds_start, ds_end]`` (:func:`cubic_coefficients`), 1 after. A
    zero-length window is the step.

    Args:
        ds_start: Start of the double-support window [s].
        ds_end: End of the window [s], ``>= ds_start``.
        step_start, step_end: Optional interval of the step the basis belongs to; the window
            must lie inside it.

    Raises:
        InvalidInput: a non-finite time, a reversed window, or a window outside its step.
    """
    a = check_finite('ds_start', ds_start)
    b = check_finite('ds_end', ds_end)
    if b < a:
        raise InvalidInput(f'double-support window ends (ds_end={b}) before it starts '
                           f'(ds_start={a})')
    if step_start is not None and a < check_finite('step_start', step_start) - 1e-12:
        raise InvalidInput(f'double-support window start {a} lies before its step starts '
                           f'at {step_start}')
    if step_end is not None and b > check_finite('step_end', step_end) + 1e-12:
        raise InvalidInput(f'double-support window end {b} lies after its step ends '
                           f'at {step_end}')
    d = b - a
    if d == 0.0:
        return step_basis(a)
    return PiecewisePolynomial([a, b], [cubic_coefficients(d), [1.0, 0.0, 0.0, 0.0]],
                               before=0.0)


def zmp_basis(kind: str, t_touchdown: float, double_support: float = 0.0) -> PiecewisePolynomial:
    """The ZMP transfer onto a foot that touches down at ``t_touchdown``.

    ``'step'``: the ZMP jumps at touchdown; ``'cubic'``: it moves over the double-support
    window ``[t_touchdown, t_touchdown + double_support]`` (the planner's convention).
    """
    if kind == 'step':
        return step_basis(t_touchdown)
    if kind == 'cubic':
        if double_support < 0.0 or not math.isfinite(double_support):
            raise InvalidInput(f'double_support must be >= 0, got {double_support!r}')
        return cubic_basis(t_touchdown, t_touchdown + double_support)
    raise InvalidInput(f"ZMP basis must be 'step' or 'cubic', got {kind!r}")


def quintic_basis(t_lift: float, t_land: float) -> PiecewisePolynomial:
    """Swing-foot horizontal unit basis :math:`u^x_{b,swg}` (Fig. 5): rest-to-rest quintic.

    0 before lift-off, :math:`10s^3 - 15s^4 + 6s^5` during the swing, 1 after landing: zero
    velocity and acceleration at both ends.
    """
    a = check_finite('t_lift', t_lift)
    b = check_finite('t_land', t_land)
    if b <= a:
        raise InvalidInput(f'swing must land (t_land={b}) after lift-off (t_lift={a})')
    return PiecewisePolynomial([a, b], [quintic_coefficients(b - a),
                                        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]], before=0.0)


def linear_height(t_start: float, t_end: float, z_start: float,
                  z_end: float) -> PiecewisePolynomial:
    """Swing-foot height moving linearly from ``z_start`` to ``z_end`` (Fig. 5): z'' = 0."""
    a, b = check_finite('t_start', t_start), check_finite('t_end', t_end)
    if b <= a:
        raise InvalidInput(f'height profile must end (t_end={b}) after it starts ({a})')
    slope = (z_end - z_start) / (b - a)
    return PiecewisePolynomial([a, b], [[z_start, slope], [z_end, 0.0]], before=z_start)


def bump_height(t_lift: float, t_land: float, apex: float) -> PiecewisePolynomial:
    """Smooth swing-foot height :math:`16 h s^2 (1-s)^2`: 0 at both ends, ``apex`` midway."""
    a, b = check_finite('t_lift', t_lift), check_finite('t_land', t_land)
    if b <= a:
        raise InvalidInput(f'swing must land (t_land={b}) after lift-off (t_lift={a})')
    return PiecewisePolynomial([a, b], [bump_coefficients(b - a, apex),
                                        [0.0, 0.0, 0.0, 0.0, 0.0]], before=0.0)
