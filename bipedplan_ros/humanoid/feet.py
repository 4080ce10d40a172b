# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Sole references from a plan: at the foothold in support, a swing to the touchdown.

A foot the plan lists in ``plan.stance`` stands at that foothold. A foot it does not list
swings, from the moment it left the stance (lift-off, the end of the double support) to
the plan's next foothold of its side at that step's touchdown time:

* horizontally (x, y and yaw) the rest-to-rest quintic of Fig. 5 and eq. (24),
  :func:`~bipedplan_ros.core.basis.quintic_coefficients`;
* vertically the bump of apex ``swing_height``,
  :func:`~bipedplan_ros.core.basis.bump_coefficients`, which the swing compensation of
  (21)-(24) assumes.

A replan that moves the foothold or the touchdown time mid-swing retargets the swing
smoothly: a quintic from the reference's present position, velocity and acceleration to
the new foothold at rest, so the reference stays twice differentiable. Close to touchdown
the target is frozen (the foot lands where it was going).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ..core.basis import bump_coefficients, quintic_coefficients

SIDES = ('left', 'right')
# [s] No retargeting this close to the touchdown. Short, as the planner's swing_foot_acceleration
# (sim.HUMANOID_PARAMS) keeps the late moves small enough to follow. At 0.04 without that
# bound a backward push 50 ms before touchdown left the foot 12 cm from the foothold the
# planner moved on to, and the planner never learns where the foot landed.
FREEZE_BEFORE_TOUCHDOWN = 0.02
RETARGET_DISTANCE = 5e-4         # [m] smaller foothold moves are ignored
RETARGET_TIME = 1e-3             # [s] smaller touchdown-time moves are ignored
MIN_SWING = 0.05                 # [s] shortest swing a retarget plans


@dataclass(frozen=True)
class SoleReference:
    """One sole's planned pose and velocity at one instant (world frame).

    Attributes:
        position: Sole centre (bottom face) [m] (3,).
        yaw: Heading [rad].
        velocity: [m/s] (3,).
        yaw_rate: [rad/s].
        support: The foot is on the ground (the plan's stance).
    """

    position: np.ndarray
    yaw: float
    velocity: np.ndarray
    yaw_rate: float
    support: bool


def quintic_from_state(start: np.ndarray, end: np.ndarray, duration: float) -> np.ndarray:
    """Ascending coefficients of the quintics from ``start`` to ``end`` in local time.

    ``start`` is (position, velocity, acceleration) per axis, shape (3, K); the quintic
    reaches ``end`` (K,) at ``duration`` [s] with zero velocity and acceleration. From rest
    it is ``start + (end - start)`` :func:`quintic_coefficients` (the swing of Fig. 5).

    Returns:
        Coefficients (6, K).
    """
    p0, v0, a0 = (np.asarray(row, dtype=float) for row in start)
    d = float(duration)
    coeffs = np.zeros((6, p0.size))
    coeffs[0], coeffs[1], coeffs[2] = p0, v0, 0.5 * a0
    # The last three coefficients meet p(d) = end, p'(d) = 0, p''(d) = 0.
    rest = np.array([end - (p0 + v0 * d + 0.5 * a0 * d**2), -(v0 + a0 * d), -a0])
    powers = np.array([[d**3, d**4, d**5],
                       [3 * d**2, 4 * d**3, 5 * d**4],
                       [6 * d, 12 * d**2, 20 * d**3]])
    coeffs[3:] = np.linalg.solve(powers, rest)
    return coeffs


def _evaluate(coeffs: np.ndarray, s: float, order: int) -> np.ndarray:
    """Derivative ``order`` of ascending polynomial coefficients (n, K) at local time s."""
    c = coeffs
    for _ in range(order):
        c = c[1:] * np.arange(1, c.shape[0])[:, None]
    powers = s ** np.arange(c.shape[0])
    return powers @ c


class _Swing:
    """One swing: horizontal quintics in (x, y, yaw) and a height profile.

    Both are polynomials in local time from their own start.
    """

    def __init__(self, t: float, start_xy: np.ndarray, start_yaw: float,
                 target_xy: np.ndarray, target_yaw: float, touchdown: float,
                 apex: float) -> None:
        duration = max(touchdown - t, MIN_SWING)
        start = np.array([*start_xy, start_yaw])
        end = np.array([*target_xy, _unwrap(target_yaw, start_yaw)])
        unit = quintic_coefficients(duration)
        self.planar = unit[:, None] * (end - start)[None, :]
        self.planar[0] += start
        self.planar_start = t
        self.height = np.concatenate([bump_coefficients(duration, apex), [0.0]])[:, None]
        self.height_start = t
        self.target = end
        self.touchdown = t + duration

    def retarget(self, t: float, target_xy: np.ndarray, target_yaw: float,
                 touchdown: float) -> None:
        """Aim at a new foothold and/or touchdown time from the present reference state."""
        if self.touchdown - t < FREEZE_BEFORE_TOUCHDOWN:
            return
        end = np.array([*target_xy, _unwrap(target_yaw, self.target[2])])
        moved = np.abs(end[:2] - self.target[:2]).max() > RETARGET_DISTANCE
        turned = abs(end[2] - self.target[2]) > RETARGET_DISTANCE
        retimed = abs(touchdown - self.touchdown) > RETARGET_TIME
        if not (moved or turned or retimed):
            return
        duration = max(touchdown - t, MIN_SWING)
        state = self._state(self.planar, t - self.planar_start)
        self.planar, self.planar_start = quintic_from_state(state, end, duration), t
        if retimed:
            height = self._state(self.height, t - self.height_start)
            self.height = quintic_from_state(height, np.zeros(1), duration)
            self.height_start = t
        self.target, self.touchdown = end, t + duration

    @staticmethod
    def _state(coeffs: np.ndarray, s: float) -> np.ndarray:
        return np.stack([_evaluate(coeffs, s, k) for k in range(3)])

    def reference(self, t: float) -> SoleReference:
        """The swing's pose and velocity at ``t`` (held at the foothold after touchdown)."""
        s = min(t, self.touchdown) - self.planar_start
        h = min(t, self.touchdown) - self.height_start
        planar, planar_rate = _evaluate(self.planar, s, 0), _evaluate(self.planar, s, 1)
        z, z_rate = _evaluate(self.height, h, 0)[0], _evaluate(self.height, h, 1)[0]
        if t >= self.touchdown:
            planar_rate, z_rate = np.zeros(3), 0.0
        return SoleReference(np.array([planar[0], planar[1], max(z, 0.0)]), float(planar[2]),
                             np.array([planar_rate[0], planar_rate[1], z_rate]),
                             float(planar_rate[2]), support=False)


def _unwrap(yaw: float, near: float) -> float:
    """``yaw`` shifted by whole turns to lie within pi of ``near``."""
    return near + (yaw - near + math.pi) % (2.0 * math.pi) - math.pi


class SoleReferences:
    """Both soles' references, followed from plan to plan.

    Args:
        swing_height: Apex of the swing [m] (the planner's ``swing_height``).

    Call :meth:`update` with every new plan, then :meth:`at` for the references at a time.
    """

    def __init__(self, swing_height: float) -> None:
        self.swing_height = float(swing_height)
        self._support: dict[str, tuple[np.ndarray, float]] = {}
        self._swings: dict[str, _Swing] = {}

    def update(self, plan, t: float) -> None:
        """Take the feet on the ground and the next footholds from ``plan`` at ``t`` [s]."""
        stance = {step.side: step for step in plan.stance}
        for side in SIDES:
            if side in stance:
                self._land(side, stance[side])
                continue
            step = next((s for s in plan.footsteps if s.side == side), None)
            if step is None:
                continue                        # (not planned: holds where it is)
            swing = self._swings.get(side)
            if swing is None:
                start_xy, start_yaw = self._support.get(side, (step.position, step.yaw))
                self._swings[side] = _Swing(t, start_xy, start_yaw, step.position,
                                            step.yaw, step.touchdown_time, self.swing_height)
            else:
                swing.retarget(t, step.position, step.yaw, step.touchdown_time)

    def _land(self, side: str, step) -> None:
        swing = self._swings.pop(side, None)
        if swing is not None:
            # Where the swing put the foot (the last retarget may have been frozen).
            self._support[side] = (swing.target[:2].copy(), float(swing.target[2]))
        elif side not in self._support:
            self._support[side] = (np.array(step.position, dtype=float), float(step.yaw))

    def at(self, t: float) -> dict[str, SoleReference]:
        """Both soles' references at ``t`` [s], by side."""
        out = {}
        for side in SIDES:
            swing = self._swings.get(side)
            if swing is not None:
                out[side] = swing.reference(t)
            elif side in self._support:
                xy, yaw = self._support[side]
                out[side] = SoleReference(np.array([xy[0], xy[1], 0.0]), yaw, np.zeros(3),
                                          0.0, support=True)
        return out
