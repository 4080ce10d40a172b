# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What ``bringup``'s node sees of a run, kept as plain numbers (no rclpy here).

The robot's latest CoM state and the span of its stamps, the steps taken (a step is
counted for each touchdown of the previous plan that a plan arriving is stamped at or
after, to a microsecond), the state -> references latency of every plan, the marker
arrays, the planner's last status on ``/diagnostics`` and the robot's (a humanoid that
fell says so), the CoM's lowest height, the real-time factor (the robot's own when it
reports one, else simulated seconds of the state stamps over wall seconds since
:meth:`Observations.start_clock`), the robot's clock slips and the CoP
against the planned ZMP (:class:`~.tracking.ZmpTracking`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .tracking import ZmpTracking

#: The status the planner started here publishes on /diagnostics ('<fully qualified node
#: name>: planner'), in the root namespace.
PLANNER_STATUS = '/planner_node: planner'
#: The end of the status name of each simulated robot on /diagnostics.
ROBOT_STATUS = (': humanoid', ': simulation')
#: The robot fell if its CoM came lower than this share of its first height.
FALLEN_HEIGHT = 0.6
#: The robots' control period [ns] (500 Hz).
PERIOD_NS = 2_000_000
#: A touchdown this close after a plan's stamp [ns] counts as reached by it.
TOUCHDOWN_SLACK_NS = 1_000


@dataclass
class Observations:
    """What the scenario node saw."""

    com: np.ndarray | None = None
    velocity: np.ndarray | None = None
    steps: int = 0
    next_touchdown_ns: int | None = None
    _touchdowns_ns: list[int] = field(default_factory=list)   # of the latest plan
    footholds_left: int = 0
    latencies_ns: list[int] = field(default_factory=list)
    references: int = 0
    last_plan_ns: int | None = None          # the stamp of the latest plan
    first_state_ns: int | None = None
    last_state_ns: int | None = None
    markers: int = 0
    status: Any = None
    values: dict[str, str] = field(default_factory=dict)
    planner_status: str = PLANNER_STATUS     # the name of the planner's status
    robot_level: int | None = None           # the robot's last status level
    robot_message: str = ''
    robot_fell: bool = False                 # the robot said it fell
    robot_values: dict[str, str] = field(default_factory=dict)   # its last status' values
    heights: list[float] = field(default_factory=list)   # [first, lowest] CoM z [m]
    clock_origin: tuple[int, float] | None = None   # (stamp [ns], wall [s]) at the start
    clock_last: tuple[int, float] | None = None
    started: bool = False                    # start_clock was called
    zmp: ZmpTracking = field(default_factory=lambda: ZmpTracking(PERIOD_NS))

    def see_state(self, stamp_ns: int, com: np.ndarray, velocity: np.ndarray,
                  wall: float | None = None) -> None:
        """Keep the robot's CoM position [m] and velocity [m/s] stamped ``stamp_ns``.

        :param com: (x, y) or (x, y, z).
        :param wall: when it came [s, a monotonic clock], for the real-time factor.
        """
        if self.first_state_ns is None:
            self.first_state_ns = stamp_ns
        self.last_state_ns = stamp_ns
        self.com = com[:2]
        self.velocity = velocity[:2]
        if len(com) > 2:
            z = float(com[2])
            self.heights = [z, z] if not self.heights else [self.heights[0],
                                                            min(self.heights[1], z)]
        if wall is not None and self.started:
            if self.clock_origin is None:
                self.clock_origin = (stamp_ns, wall)
            self.clock_last = (stamp_ns, wall)

    def start_clock(self) -> None:
        """The scenario starts: the real-time factor counts from the next state."""
        self.started = True

    @property
    def fell(self) -> bool:
        """The robot said it fell, or its CoM sank below FALLEN_HEIGHT of its first height."""
        sank = bool(self.heights) and self.heights[1] < FALLEN_HEIGHT * self.heights[0]
        return self.robot_fell or sank

    def real_time_factor(self) -> float | None:
        """Simulated over wall time since the start (None before a second state).

        The robot's own figure when it reports one on /diagnostics (``real_time_factor``,
        humanoid_sim): a real-time robot that falls behind slips its clock forward, and
        its state stamps then move on with the wall clock however far behind it was.
        """
        try:
            return float(self.robot_values['real_time_factor'])
        except (KeyError, ValueError):
            pass
        if self.clock_origin is None or self.clock_last is None:
            return None
        wall = self.clock_last[1] - self.clock_origin[1]
        if wall <= 0.0:
            return None
        return (self.clock_last[0] - self.clock_origin[0]) / 1e9 / wall

    def robot_slips(self) -> int | None:
        """How often a real-time robot slipped its clock forward (None: not reported)."""
        try:
            return int(self.robot_values['slips'])
        except (KeyError, ValueError):
            return None

    def see_plan(self, stamp_ns: int, latency_ns: int | None,
                 touchdowns_ns: Sequence[int]) -> None:
        """Count a plan, its latency and, if the planned touchdown has passed, a step.

        :param latency_ns: None when unknown.
        :param touchdowns_ns: the plan's touchdown times [ns], the next one first.
        """
        if latency_ns is not None:
            self.latencies_ns.append(latency_ns)
        self.last_plan_ns = stamp_ns
        self.references += 1
        # Each touchdown the previous plan had that this plan's time has reached is a step
        # (a node that falls behind gets only the latest plan: it may miss several). A
        # touchdown planned at a state's time can be stamped a nanosecond after it, and the
        # plan of that state no longer lists it: "reached" is within TOUCHDOWN_SLACK_NS,
        # less the touchdowns this plan still has that near.
        near = stamp_ns + TOUCHDOWN_SLACK_NS
        passed = (sum(1 for t in self._touchdowns_ns if t <= near)
                  - sum(1 for t in touchdowns_ns if t <= near))
        self.steps += max(0, passed)
        self._touchdowns_ns = [int(t) for t in touchdowns_ns]
        self.next_touchdown_ns = int(touchdowns_ns[0]) if len(touchdowns_ns) else None
        self.footholds_left = len(touchdowns_ns)
        self.zmp.see_walking(stamp_ns, len(touchdowns_ns) > 0)

    def see_diagnostics(self, statuses: Iterable[Any]) -> None:
        """Keep the planner's and the robot's status from one DiagnosticArray."""
        for status in statuses:
            if status.name == self.planner_status:
                self.status = status
                self.values = {kv.key: kv.value for kv in status.values}
            elif status.name.endswith(ROBOT_STATUS):
                level = status.level
                self.robot_level = level[0] if isinstance(level, bytes) else int(level)
                self.robot_message = status.message
                self.robot_values = {kv.key: kv.value for kv in status.values}
                if self.robot_level >= 2 and 'fallen' in status.message:
                    self.robot_fell = True
