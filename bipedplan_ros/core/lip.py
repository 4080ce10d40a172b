# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""The linear inverted pendulum (LIP): eq. (1) and (2) of the paper.

.. math:: \ddot x_c - \omega^2 x_c + \omega^2 x_{zmp} = 0,\qquad
          x_s = x_c - \dot x_c/\omega,\quad x_u = x_c + \dot x_c/\omega

Under a piecewise-polynomial ZMP :math:`p` the motion from :math:`(x_c, \dot x_c)(t_0)` is
closed-form in the two coordinates:

.. math::

    x_u(t) = x_u^*(t; p) + e^{\omega (t - t_0)} (x_u(t_0) - x_u^*(t_0; p)),\qquad
    x_s(t) = e^{-\omega (t - t_0)} x_s(t_0) + S(t; t_0, p)

and the CoM stays bounded exactly when the boundedness constraint (4)/(6),
:math:`x_u(t_0) = x_u^*(t_0; p)`, holds.
"""

from __future__ import annotations

import math

import numpy as np

from .basis import ArrayLike, PiecewisePolynomial
# The checks live in core.checks and the constant in core.constants; importable here too.
from .checks import check_omega as check_omega
from .checks import check_state as check_state
from .checks import require_finite as require_finite
from .constants import GRAVITY as GRAVITY
from ..exceptions import InvalidInput


def omega_from_height(com_height: float, gravity: float = GRAVITY) -> float:
    r"""Natural frequency :math:`\omega = \sqrt{g / z_c}` [1/s] of eq. (1).

    Raises:
        InvalidInput: a non-positive or non-finite height or gravity.
    """
    for name, value in (('com_height', com_height), ('gravity', gravity)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
            raise InvalidInput(f'{name} must be a positive finite number, got {value!r}')
    return math.sqrt(gravity / com_height)


def unstable_coordinate(position: ArrayLike, velocity: ArrayLike, omega: float) -> np.ndarray:
    r"""Capture point / divergent component :math:`x_u = x_c + \dot x_c/\omega` (2) [m]."""
    return np.asarray(position, dtype=float) + np.asarray(velocity, dtype=float) / omega


def stable_coordinate(position: ArrayLike, velocity: ArrayLike, omega: float) -> np.ndarray:
    r"""Convergent component :math:`x_s = x_c - \dot x_c/\omega` (2) [m]."""
    return np.asarray(position, dtype=float) - np.asarray(velocity, dtype=float) / omega


class LipTrajectory:
    """The exact LIP motion along one axis, from a state, under a piecewise-polynomial ZMP.

    Args:
        omega: Natural frequency [1/s].
        zmp: ZMP trajectory [m].
        t0: Time of the initial state [s].
        position: CoM position at ``t0`` [m].
        velocity: CoM velocity at ``t0`` [m/s].
    """

    def __init__(self, omega: float, zmp: PiecewisePolynomial, t0: float, position: float,
                 velocity: float) -> None:
        self.omega = check_omega(omega)
        if not math.isfinite(t0):
            raise InvalidInput(f't0 must be finite, got {t0!r}')
        position, velocity = check_state(position, velocity)
        self.zmp = zmp
        self.t0 = float(t0)
        self.x_u0 = position + velocity / self.omega
        self.x_s0 = position - velocity / self.omega
        self.x_u_star0 = float(zmp.x_u_star(self.t0, self.omega))

    @property
    def boundedness_error(self) -> float:
        """:math:`x_u(t_0) - x_u^*(t_0; p)` [m]: zero exactly when the CoM stays bounded."""
        return self.x_u0 - self.x_u_star0

    def x_u(self, t: ArrayLike) -> np.ndarray:
        """Unstable coordinate (capture point) at times ``t`` [m]."""
        t = np.asarray(t, dtype=float)
        w = self.omega
        err = self.boundedness_error
        out = self.zmp.x_u_star(t, w)
        if err != 0.0:
            out = out + np.exp(w * (t - self.t0)) * err
        return out

    def x_s(self, t: ArrayLike) -> np.ndarray:
        """Stable coordinate at times ``t >= t0`` [m]."""
        t = np.asarray(t, dtype=float)
        return (np.exp(-self.omega * (t - self.t0)) * self.x_s0
                + self.zmp.stable_convolution(self.t0, t, self.omega))

    def com(self, t: ArrayLike) -> np.ndarray:
        """CoM position at times ``t >= t0`` [m]."""
        return 0.5 * (self.x_u(t) + self.x_s(t))

    def com_velocity(self, t: ArrayLike) -> np.ndarray:
        """CoM velocity at times ``t >= t0`` [m/s]."""
        return 0.5 * self.omega * (self.x_u(t) - self.x_s(t))

    def com_acceleration(self, t: ArrayLike) -> np.ndarray:
        """CoM acceleration from eq. (1) [m/s^2]."""
        return self.omega**2 * (self.com(t) - self.zmp(t))
