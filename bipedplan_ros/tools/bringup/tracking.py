# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""How closely the robot's measured centre of pressure follows the planned ZMP (no rclpy).

The robot publishes ``measured_zmp`` stamped with the state that ends the control period
whose contact forces it measured, at the period's start; the planner publishes a
``zmp_reference`` stamped with each state it answers. So the CoP stamped ``s`` is compared
with the planned ZMP at ``s - period`` of the plan in force then: the latest one stamped
at or before ``s - period`` (in lockstep exactly the plan the robot stepped on). A CoP
waits until a plan stamped at or after that time has come (the plans come in stamp order
on their topic, the CoP on another), so that the plan in force is known; plans are kept
as their CDR bytes and read only when a CoP needs them.
"""

from __future__ import annotations

import bisect
from collections import deque
import math

import numpy as np

from ...ros.paths import read_path

#: Plans kept before the oldest CoP still waiting for its plan.
KEEP_PLANS = 4


class ZmpTracking:
    """The measured CoP against the planned ZMP, message by message.

    Args:
        period_ns: The robot's control period [ns].
    """

    def __init__(self, period_ns: int) -> None:
        self.period_ns = int(period_ns)
        self._stamps: list[int] = []                 # plan stamps, increasing
        self._plans: dict[int, bytes] = {}
        self._read: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._walking: dict[int, bool] = {}
        self._cops: deque[tuple[int, float, float]] = deque()
        self.squares: list[float] = []               # |CoP - ZMP|^2 [m^2], per CoP
        self.walking: list[bool] = []                # whether its plan was walking
        self.cops = 0                                # CoPs received

    def see_plan(self, stamp_ns: int, data: bytes) -> None:
        """A ``zmp_reference`` (its CDR bytes) stamped ``stamp_ns``."""
        if stamp_ns not in self._plans:
            bisect.insort(self._stamps, stamp_ns)
        self._plans[stamp_ns] = data
        self._read.pop(stamp_ns, None)
        self._match()

    def see_walking(self, stamp_ns: int, walking: bool) -> None:
        """Whether the plan stamped ``stamp_ns`` walks (has footholds ahead)."""
        if not self._stamps or stamp_ns >= self._stamps[0]:
            self._walking[stamp_ns] = walking

    def see_cop(self, stamp_ns: int, x: float, y: float) -> None:
        """A ``measured_zmp`` (x, y) [m] stamped ``stamp_ns``."""
        self.cops += 1
        self._cops.append((stamp_ns, x, y))
        self._match()

    def finish(self) -> None:
        """Compare the CoPs still waiting with the plans there are (the run is over)."""
        self._match(final=True)

    def rms(self, walking_only: bool = False) -> float:
        """RMS distance [m] of the CoP to the planned ZMP; NaN without a comparison."""
        squares = [e for e, w in zip(self.squares, self.walking) if w or not walking_only]
        return math.sqrt(sum(squares) / len(squares)) if squares else math.nan

    def _match(self, final: bool = False) -> None:
        """Compare each waiting CoP whose plan in force is known."""
        while self._cops and self._stamps:
            stamp_ns, x, y = self._cops[0]
            t_ns = stamp_ns - self.period_ns
            if not final and self._stamps[-1] < t_ns:
                return                     # a plan for t may still come
            self._cops.popleft()
            k = bisect.bisect_right(self._stamps, t_ns) - 1
            if k < 0:
                continue                   # before the first plan
            plan = self._stamps[k]
            zmp = self._zmp(plan, t_ns)
            if zmp is not None:
                self.squares.append((x - zmp[0]) ** 2 + (y - zmp[1]) ** 2)
                self.walking.append(self._walking.get(plan, False))
            self._forget(k)

    def _zmp(self, plan: int, t_ns: int) -> np.ndarray | None:
        """The planned ZMP (2,) of the plan stamped ``plan`` at ``t_ns``."""
        if plan not in self._read:
            try:
                path = read_path(self._plans[plan])
            except Exception:  # noqa: BLE001 - a plan it cannot read is not compared
                self._read[plan] = (np.zeros(0), np.zeros((0, 2)))
            else:
                self._read[plan] = (path.times_ns.astype(float), path.positions[:, :2])
        times, xy = self._read[plan]
        if not len(times):
            return None
        return np.array([np.interp(float(t_ns), times, xy[:, 0]),
                         np.interp(float(t_ns), times, xy[:, 1])])

    def _forget(self, k: int) -> None:
        """Drop the plans more than KEEP_PLANS before the one at index ``k``."""
        drop = self._stamps[:max(0, k - KEEP_PLANS)]
        if drop:
            del self._stamps[:len(drop)]
            for stamp in drop:
                self._plans.pop(stamp, None)
                self._read.pop(stamp, None)
                self._walking.pop(stamp, None)
