# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Footholds: the :class:`Footstep` record and nominal footsteps towards a goal pose."""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from .checks import require_finite
# The foot and the goal limit are defined in constants; importable here too.
from .constants import FOOT_LENGTH as FOOT_LENGTH
from .constants import FOOT_WIDTH as FOOT_WIDTH
from .constants import MAX_GOAL_DISTANCE as MAX_GOAL_DISTANCE
from ..exceptions import InvalidInput

LEFT, RIGHT = 'left', 'right'
MAX_TURN_PER_STEP = 0.3   # [rad] nominal heading change of one step


def side_sign(side: str) -> float:
    """+1 for the left foot, -1 for the right one (y is left)."""
    return 1.0 if side == LEFT else -1.0


def other_side(side: str) -> str:
    """The other foot."""
    return RIGHT if side == LEFT else LEFT


def rotation(yaw: float) -> np.ndarray:
    """2-D rotation matrix of angle ``yaw`` [rad]."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def wrap_angle(angle: float) -> float:
    """Angle wrapped into [-pi, pi) [rad]."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True, eq=False)
class Footstep:
    """A foothold: where a foot is (or will be) on the ground, and from when."""

    position: np.ndarray   # [m] (x, y) in the world frame
    yaw: float             # [rad] heading of the foot
    side: str              # 'left' or 'right'
    touchdown_time: float  # [s] absolute time the foot lands (-inf: already standing)

    def moved(self, position: np.ndarray | None = None,
              touchdown_time: float | None = None) -> 'Footstep':
        """A copy with another position and/or touchdown time."""
        return Footstep(self.position if position is None else np.asarray(position, float),
                        self.yaw, self.side,
                        self.touchdown_time if touchdown_time is None else touchdown_time)


def check_pose(x: float, y: float, yaw: float) -> tuple[float, float, float]:
    """Return a finite goal pose or raise :class:`InvalidInput` naming the bad value."""
    return require_finite(goal_x=x, goal_y=y, goal_yaw=yaw)  # type: ignore[return-value]


def nominal_footsteps(stance: Footstep, swing: Footstep, goal: tuple[float, float, float],
                      step_length: float, step_width: float, lateral_step: float
                      ) -> list[Footstep]:
    """Nominal footholds from the standing feet to feet together at ``goal``.

    The mid-point of the feet moves on a straight line to the goal while the heading turns
    to the goal's yaw; feet alternate starting with ``swing``; the last step brings the feet
    together at the goal. Touchdown times are left as NaN for the planner to set.

    Args:
        stance: The foot that stays on the ground first.
        swing: The foot that takes the first step.
        goal: Goal pose (x [m], y [m], yaw [rad]) of the mid-point between the feet.
        step_length: Largest nominal advance along the heading per step [m].
        step_width: Lateral distance between the feet [m].
        lateral_step: Largest nominal sideways advance of the mid-point per step [m].
    """
    gx, gy, gyaw = check_pose(*goal)
    mid0 = 0.5 * (stance.position + swing.position)
    yaw0 = stance.yaw
    delta = np.array([gx, gy]) - mid0
    if float(np.hypot(*delta)) > MAX_GOAL_DISTANCE:
        raise InvalidInput(f'goal ({gx:.3g}, {gy:.3g}) is {np.hypot(*delta):.3g} m away, '
                           f'beyond the {MAX_GOAL_DISTANCE:g} m the planner accepts')
    local = rotation(yaw0).T @ delta
    dyaw = wrap_angle(gyaw - yaw0)
    n = max(math.ceil(abs(local[0]) / max(step_length, 1e-6) - 1e-9),
            math.ceil(abs(local[1]) / max(lateral_step, 1e-6) - 1e-9),
            math.ceil(abs(dyaw) / MAX_TURN_PER_STEP - 1e-9), 1)
    steps: list[Footstep] = []
    side = swing.side
    for j in range(1, n + 1):
        mid = mid0 + delta * (j / n)
        yaw = yaw0 + dyaw * (j / n)
        offset = rotation(yaw) @ np.array([0.0, 0.5 * step_width * side_sign(side)])
        steps.append(Footstep(mid + offset, yaw, side, math.nan))
        side = other_side(side)
    # Feet together at the goal.
    offset = rotation(gyaw) @ np.array([0.0, 0.5 * step_width * side_sign(side)])
    steps.append(Footstep(np.array([gx, gy]) + offset, gyaw, side, math.nan))
    return steps


def in_place_footsteps(stance: Footstep, swing: Footstep, count: int) -> list[Footstep]:
    """Nominal footholds stepping in place ``count`` times (for recovering while standing)."""
    steps = []
    feet = {stance.side: stance, swing.side: swing}
    side = swing.side
    for _ in range(count):
        f = feet[side]
        steps.append(Footstep(f.position.copy(), f.yaw, side, math.nan))
        side = other_side(side)
    return steps
