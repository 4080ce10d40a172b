# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The in-process node of ``bringup``: it sends the goal and the pushes and watches the run.

What it sees goes into ``Observations``: the robot's CoM state, the steps taken (a step
is counted when a plan arrives stamped at or after the touchdown the previous plan had
next), the state -> references latency of every plan, the marker arrays and the planner's
last status on ``/diagnostics``. rclpy is imported only when the node is made, so the
rest of bringup (and ``package_config``) imports without ROS.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: The status the planner started here publishes on /diagnostics ('<node name>: planner').
PLANNER_STATUS = 'planner_node: planner'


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


def make_scenario_node(observed: Observations) -> Any:
    """The node that sends the goal and the pushes and watches the robot."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped, Vector3Stamped
    from nav_msgs.msg import Odometry, Path
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from visualization_msgs.msg import MarkerArray

    from ...ros import conversions

    class ScenarioNode(Node):
        """Sends the goal and pushes; records CoM, steps, latency and planner status."""

        def __init__(self) -> None:
            super().__init__('bringup')
            references = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                    durability=DurabilityPolicy.TRANSIENT_LOCAL)
            latest = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
            self.goal_pub = self.create_publisher(PoseStamped, 'goal_pose', 10)
            self.push_pub = self.create_publisher(Vector3Stamped, 'push', 10)
            self.create_subscription(Odometry, 'com_state', self._on_state, latest)
            # footsteps is the last of the four references the planner publishes per state.
            self.create_subscription(Path, 'footsteps', self._on_footsteps, references,
                                     raw=True)
            self.create_subscription(MarkerArray, 'plan_markers', self._on_markers,
                                     references, raw=True)
            self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)

        def now_ns(self) -> int:
            """The node's clock [ns]."""
            return self.get_clock().now().nanoseconds

        def _on_state(self, msg: Any) -> None:
            """Keep the robot's latest CoM position and velocity and the span of stamps."""
            stamp = conversions.stamp_to_ns(msg.header.stamp)
            if observed.first_state_ns is None:
                observed.first_state_ns = stamp
            observed.last_state_ns = stamp
            observed.com = np.array([msg.pose.pose.position.x, msg.pose.pose.position.y])
            observed.velocity = np.array([msg.twist.twist.linear.x, msg.twist.twist.linear.y])

        def _on_footsteps(self, data: bytes) -> None:
            """Count a plan (the CDR of its footsteps), its latency and the steps taken."""
            stamp = conversions.header_stamp_ns(data)
            observed.latencies_ns.append(self.now_ns() - stamp)
            observed.references += 1
            self._count_steps(stamp, conversions.read_path(data))

        def _count_steps(self, stamp_ns: int, footsteps: Any) -> None:
            """A step is taken once a plan comes at or after the previous plan's touchdown."""
            if observed.next_touchdown_ns is not None and stamp_ns >= observed.next_touchdown_ns:
                observed.steps += 1
            times = footsteps.times_ns
            observed.next_touchdown_ns = int(times[0]) if len(times) else None
            observed.footholds_left = len(times)

        def _on_markers(self, data: bytes) -> None:
            """Count a marker array."""
            observed.markers += 1

        def _on_diagnostics(self, msg: Any) -> None:
            """Keep the planner's latest status and its key-value pairs."""
            for status in msg.status:
                if status.name == PLANNER_STATUS:
                    observed.status = status
                    observed.values = {kv.key: kv.value for kv in status.values}

        def send_goal(self, x: float, y: float, frame: str) -> None:
            """Publish the goal (x, y) [m] in ``frame``, facing along x."""
            goal = PoseStamped()
            goal.header.frame_id = frame
            conversions.set_stamp(goal.header.stamp, self.now_ns())
            goal.pose.position.x, goal.pose.position.y = x, y
            goal.pose.orientation.w = 1.0
            self.goal_pub.publish(goal)

        def send_push(self, vx: float, vy: float, frame: str) -> None:
            """Publish a push: (vx, vy) [m/s] added to the robot's CoM velocity."""
            push = Vector3Stamped()
            push.header.frame_id = frame
            conversions.set_stamp(push.header.stamp, self.now_ns())
            push.vector.x, push.vector.y = vx, vy
            self.push_pub.publish(push)

    return ScenarioNode()
