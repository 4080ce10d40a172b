# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The controller's references from sampled paths (the planner's topics), without ROS.

The planner publishes its ZMP, CoM and sole references as poses ``sample_period`` apart
(40 ms by default), each stamped with its time. Between two samples they are interpolated
by cubic Hermite segments whose slopes are the centred differences of the neighbouring
samples (Catmull-Rom): continuous in value and slope, so the IK targets, and the inertial
feed-forward taken from their changes, have no kinks at the samples. A sole is in support
where its path lies on the floor (the planner's support samples are at z = 0, a swing
rises above it between two of them); outside a path the first or last pose is held.
"""

from __future__ import annotations

import math

import numpy as np

from .controller import References
from .feet import SIDES, SoleReference

ON_FLOOR = 1e-6     # [m] a sole reference this low is in support


class SampledPath:
    """Samples ``values`` (N, K) at increasing ``times`` (N,) [s], interpolated C1."""

    def __init__(self, times: np.ndarray, values: np.ndarray) -> None:
        self.times = np.asarray(times, dtype=float)
        self.values = np.asarray(values, dtype=float).reshape(len(self.times), -1)
        if len(self.times) == 0:
            raise ValueError('a reference path needs at least one pose')
        gaps = np.diff(self.times)
        if np.any(gaps <= 0.0):
            raise ValueError('reference pose stamps must increase')
        slopes = np.zeros_like(self.values)
        if len(self.times) > 2:
            slopes[1:-1] = ((self.values[2:] - self.values[:-2])
                            / (self.times[2:] - self.times[:-2])[:, None])
        self.slopes = slopes

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Value (K,) and its rate (K,) per second at ``t`` [s]."""
        times = self.times
        if len(times) == 1 or t <= times[0]:
            return self.values[0].copy(), np.zeros(self.values.shape[1])
        if t >= times[-1]:
            return self.values[-1].copy(), np.zeros(self.values.shape[1])
        k = int(np.searchsorted(times, t, side='right')) - 1
        h = times[k + 1] - times[k]
        s = (t - times[k]) / h
        p0, p1 = self.values[k], self.values[k + 1]
        m0, m1 = self.slopes[k] * h, self.slopes[k + 1] * h
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        value = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1
        d00, d10 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1
        d01, d11 = -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
        rate = (d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1) / h
        return value, rate

    def linear(self, t: float) -> np.ndarray:
        """Value (K,) at ``t`` [s] interpolated linearly (no overshoot between samples)."""
        return np.array([np.interp(t, self.times, column) for column in self.values.T])


class PathReferences:
    """The latest ZMP, CoM and sole paths, and the controller's references from them.

    Args:
        omega: LIP natural frequency [1/s] (for the capture point of the CoM path).
        zmp: Where the ZMP is held before any path arrives [m] (2,).
        soles: The soles' poses before any path arrives: position (3,) [m], yaw [rad],
            by side.
    """

    def __init__(self, omega: float, zmp: np.ndarray,
                 soles: dict[str, tuple[np.ndarray, float]]) -> None:
        self.omega = float(omega)
        self.zmp = SampledPath(np.zeros(1), np.asarray(zmp, dtype=float)[None, :2])
        self.com: SampledPath | None = None
        self.soles = {side: SampledPath(np.zeros(1), np.array([[*pose[0][:3], pose[1]]]))
                      for side, pose in soles.items()}

    def set_zmp(self, times: np.ndarray, positions: np.ndarray) -> None:
        """A new ZMP path: times (N,) [s], positions (N, >=2) [m]."""
        self.zmp = SampledPath(times, np.asarray(positions)[:, :2])

    def set_com(self, times: np.ndarray, positions: np.ndarray) -> None:
        """A new CoM path: times (N,) [s], positions (N, >=2) [m]."""
        self.com = SampledPath(times, np.asarray(positions)[:, :2])

    def set_sole(self, side: str, times: np.ndarray, positions: np.ndarray,
                 yaws: np.ndarray) -> None:
        """A new path of one sole: times (N,) [s], positions (N, 3) [m], yaws (N,) [rad]."""
        values = np.column_stack([np.asarray(positions)[:, :3], np.unwrap(yaws)])
        self.soles[side] = SampledPath(times, values)

    def at(self, t: float, sole_time: float | None = None) -> References:
        """The references at ``t`` [s], the soles' at ``sole_time`` (default ``t``)."""
        zmp, _ = self.zmp.at(t)
        if self.com is not None:
            com, com_rate = self.com.at(t)
            dcm = com + com_rate / self.omega
        else:
            dcm = zmp
        when = t if sole_time is None else sole_time
        return References(zmp, dcm, {side: self._sole(side, when) for side in SIDES})

    def _sole(self, side: str, t: float) -> SoleReference:
        path = self.soles[side]
        value, rate = path.at(t)
        support = path.linear(t)[2] <= ON_FLOOR
        if support:
            rate = np.zeros_like(rate)
        position = np.array([value[0], value[1], max(value[2], 0.0)])
        yaw = math.remainder(float(value[3]), 2.0 * math.pi)
        return SoleReference(position, yaw, rate[:3].copy(), float(rate[3]), support)
