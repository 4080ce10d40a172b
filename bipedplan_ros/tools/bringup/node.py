# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The in-process node of ``bringup``: it sends the goal and the pushes and watches the run.

Its callbacks turn messages into numbers for ``Observations``. This is the one part of
bringup that imports rclpy at module level: ``Bringup.run`` imports it when the run
starts, so that the rest of bringup (and ``package_config``) imports without ROS.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from visualization_msgs.msg import MarkerArray

from .observations import Observations
from ...ros import checks, paths


class ScenarioNode(Node):
    """Sends the goal and pushes; records CoM, steps, latency and planner status."""

    def __init__(self, observed: Observations) -> None:
        super().__init__('bringup')
        self.observed = observed
        references = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
        latest = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.goal_pub = self.create_publisher(PoseStamped, 'goal_pose', 10)
        self.push_pub = self.create_publisher(Vector3Stamped, 'push', 10)
        self.create_subscription(Odometry, 'com_state', self._on_state, latest)
        # footsteps is the last of the four references the planner publishes per state.
        self.create_subscription(Path, 'footsteps', self._on_footsteps, references, raw=True)
        self.create_subscription(MarkerArray, 'plan_markers', self._on_markers, references,
                                 raw=True)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)

    def now_ns(self) -> int:
        """The node's clock [ns]."""
        return self.get_clock().now().nanoseconds

    def _on_state(self, msg: Odometry) -> None:
        """The robot's CoM position and velocity."""
        self.observed.see_state(
            checks.stamp_to_ns(msg.header.stamp),
            np.array([msg.pose.pose.position.x, msg.pose.pose.position.y]),
            np.array([msg.twist.twist.linear.x, msg.twist.twist.linear.y]))

    def _on_footsteps(self, data: bytes) -> None:
        """A plan, told by the CDR of its footsteps: its latency and its touchdown times."""
        stamp = checks.header_stamp_ns(data)
        latency = self.now_ns() - stamp
        self.observed.see_plan(stamp, latency, paths.read_path(data).times_ns)

    def _on_markers(self, data: bytes) -> None:
        """Count a marker array."""
        self.observed.markers += 1

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        """The planner's status, among the others on /diagnostics."""
        self.observed.see_diagnostics(msg.status)

    def send_goal(self, x: float, y: float, frame: str) -> None:
        """Publish the goal (x, y) [m] in ``frame``, facing along x."""
        goal = PoseStamped()
        goal.header.frame_id = frame
        checks.set_stamp(goal.header.stamp, self.now_ns())
        goal.pose.position.x, goal.pose.position.y = x, y
        goal.pose.orientation.w = 1.0
        self.goal_pub.publish(goal)

    def send_push(self, vx: float, vy: float, frame: str) -> None:
        """Publish a push: (vx, vy) [m/s] added to the robot's CoM velocity."""
        push = Vector3Stamped()
        push.header.frame_id = frame
        checks.set_stamp(push.header.stamp, self.now_ns())
        push.vector.x, push.vector.y = vx, vy
        self.push_pub.publish(push)
