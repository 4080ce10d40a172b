# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The benchmark scenario: fixed footholds with touchdown times, and the exact LIP step.

The ZMP reference of the baselines is the centre of the support: it moves linearly from
one foot to the next in the ``double_support`` after each touchdown (0: a Heaviside switch,
the paper's step basis). The support region is the foot's rectangle, the hull of both feet
in a double support, and while standing before the first and after the last step.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

# The planner's footprint, so that the baselines' supports are the planner's.
from ....core.constants import FOOT_LENGTH, FOOT_WIDTH

__all__ = ['FOOT_LENGTH', 'FOOT_WIDTH', 'Gait', 'lip_step', 'walk_gait']


@dataclass(frozen=True)
class Gait:
    """Footholds (x, y) [m] of a walk and when each becomes the support [s].

    ``footholds[k]`` is the support foot from ``touchdowns[k]`` to ``touchdowns[k + 1]``;
    before ``touchdowns[0]`` and after the last touchdown + ``step_duration`` the robot
    stands on both feet (``start_feet`` / the last two footholds).
    """

    footholds: np.ndarray    # [m] (K, 2)
    touchdowns: np.ndarray   # [s] (K,)
    start_feet: np.ndarray   # [m] (2, 2) feet on the ground before the walk
    step_duration: float     # [s]
    double_support: float = 0.0  # [s] both feet on the ground after each touchdown

    @property
    def end_time(self) -> float:
        """When the last single support ends and the final double support starts [s]."""
        return float(self.touchdowns[-1] + self.step_duration)

    def support(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reference ZMP (support centre) and support box bounds at times ``t`` [s].

        Returns:
            ``(centre, lower, upper)``, each (N, 2) [m].
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.searchsorted(self.touchdowns, t, side='right') - 1
        half = np.array([0.5 * FOOT_LENGTH, 0.5 * FOOT_WIDTH])
        centre = np.empty((t.size, 2))
        lower = np.empty((t.size, 2))
        upper = np.empty((t.size, 2))
        single = (k >= 0) & (t < self.end_time)
        centre[single] = self.footholds[k[single]]
        lower[single] = centre[single] - half
        upper[single] = centre[single] + half
        if self.double_support > 0.0:
            since = t - self.touchdowns[np.maximum(k, 0)]
            both = single & (k >= 1) & (since < self.double_support)
            if np.any(both):
                prev = self.footholds[k[both] - 1]
                new = self.footholds[k[both]]
                ratio = (since[both] / self.double_support)[:, None]
                centre[both] = prev + ratio * (new - prev)
                lower[both] = np.minimum(prev, new) - half
                upper[both] = np.maximum(prev, new) + half
        for mask, feet in ((k < 0, self.start_feet), (t >= self.end_time, self.footholds[-2:])):
            if np.any(mask):
                centre[mask] = feet.mean(axis=0)
                lower[mask] = feet.min(axis=0) - half
                upper[mask] = feet.max(axis=0) + half
        return centre, lower, upper


def walk_gait(steps: int, length: float, width: float, step_duration: float,
              start: float, double_support: float = 0.0) -> Gait:
    """A straight walk along +x: ``steps`` footholds, the first (left) at ``start`` [s].

    The feet start side by side at x = 0, ``width`` apart; every step advances ``length``
    [m] past the other foot, and the last step brings the feet side by side again.
    """
    feet = np.array([[0.0, 0.5 * width], [0.0, -0.5 * width]])
    holds = []
    x = 0.0
    for k in range(steps):
        side = 1.0 if k % 2 == 0 else -1.0
        x = x + length if k < steps - 1 else x
        holds.append([x, 0.5 * width * side])
    # First touchdown: the right foot supports while the left swings.
    footholds = np.array([feet[1]] + holds)
    touchdowns = start + step_duration * (np.arange(steps + 1) - 1.0)
    return Gait(footholds, touchdowns, feet, step_duration, double_support)


def lip_step(omega: float, x: np.ndarray, v: np.ndarray, zmp: np.ndarray,
             dt: float) -> tuple[np.ndarray, np.ndarray]:
    r"""Exact LIP :math:`\ddot x = \omega^2 (x - p)` over ``dt`` [s] with constant ZMP ``p``."""
    c, s = math.cosh(omega * dt), math.sinh(omega * dt)
    d = x - zmp
    return zmp + c * d + s * v / omega, omega * s * d + c * v
