# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What ``bringup``'s node sees of a run, kept as plain numbers (no rclpy here).

The robot's latest CoM state and the span of its stamps, the steps taken (a step is
counted when a plan arrives stamped at or after the touchdown the previous plan had
next), the state -> references latency of every plan, the marker arrays and the
planner's last status on ``/diagnostics``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: The status the planner started here publishes on /diagnostics ('<fully qualified node
#: name>: planner'), in the root namespace.
PLANNER_STATUS = '/planner_node: planner'


@dataclass
class Observations:
    """What the scenario node saw."""

    com: np.ndarray | None = None
    velocity: np.ndarray | None = None
    steps: int = 0
    next_touchdown_ns: int | None = None
    footholds_left: int = 0
    latencies_ns: list[int] = field(default_factory=list)
    references: int = 0
    first_state_ns: int | None = None
    last_state_ns: int | None = None
    markers: int = 0
    status: Any = None
    values: dict[str, str] = field(default_factory=dict)
    planner_status: str = PLANNER_STATUS     # the name of the planner's status

    def see_state(self, stamp_ns: int, com: np.ndarray, velocity: np.ndarray) -> None:
        """Keep the robot's CoM position [m] and velocity [m/s] stamped ``stamp_ns``."""
        if self.first_state_ns is None:
            self.first_state_ns = stamp_ns
        self.last_state_ns = stamp_ns
        self.com = com
        self.velocity = velocity

    def see_plan(self, stamp_ns: int, latency_ns: int, touchdowns_ns: Sequence[int]) -> None:
        """Count a plan, its latency and, if the planned touchdown has passed, a step.

        :param touchdowns_ns: the plan's touchdown times [ns], the next one first.
        """
        self.latencies_ns.append(latency_ns)
        self.references += 1
        if self.next_touchdown_ns is not None and stamp_ns >= self.next_touchdown_ns:
            self.steps += 1
        self.next_touchdown_ns = int(touchdowns_ns[0]) if len(touchdowns_ns) else None
        self.footholds_left = len(touchdowns_ns)

    def see_diagnostics(self, statuses: Iterable[Any]) -> None:
        """Keep the planner's status and its key-value pairs from one DiagnosticArray."""
        for status in statuses:
            if status.name == self.planner_status:
                self.status = status
                self.values = {kv.key: kv.value for kv in status.values}
