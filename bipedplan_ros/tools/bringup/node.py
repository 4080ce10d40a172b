# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The in-process node of ``bringup``: it sends the goal and the pushes and watches the run.

Its callbacks turn messages into numbers for ``Observations``. This is the one part of
bringup that imports rclpy at module level: ``Bringup.run`` imports it when the run
starts, so that the rest of bringup (and ``package_config``) imports without ROS.
"""

from __future__ import annotations

import math
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
import numpy as np
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from .observations import Observations
from ...ros import checks, paths


class ScenarioNode(Node):
    """Sends the goal and pushes; records CoM, steps, latency and planner status."""

    def __init__(self, observed: Observations, robot: str | None = None,
                 lockstep: bool = False) -> None:
        """Watch the run into ``observed``.

        ``robot``: the simulated robot's node name; ``lockstep``: its stamps are its own
        time, so a plan's latency is taken from when its state came (wall clock).
        """
        super().__init__('bringup')
        self.observed = observed
        self._state_came: dict[int, int] | None = {} if lockstep else None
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
        self.create_subscription(Path, 'zmp_reference', self._on_zmp_reference, references,
                                 raw=True)
        self.create_subscription(PointStamped, 'measured_zmp', self._on_cop, 100)
        self.replan_client = self.create_client(Trigger, 'replan')
        self.robot_parameters = (self.create_client(SetParameters,
                                                    f'{robot}/set_parameters')
                                 if robot else None)

    def now_ns(self) -> int:
        """The node's clock [ns]."""
        return self.get_clock().now().nanoseconds

    def _on_state(self, msg: Odometry) -> None:
        """The robot's CoM position and velocity."""
        p, v = msg.pose.pose.position, msg.twist.twist.linear
        stamp = checks.stamp_to_ns(msg.header.stamp)
        if self._state_came is not None:
            if len(self._state_came) > 1000:
                self._state_came.clear()
            self._state_came[stamp] = time.monotonic_ns()
        self.observed.see_state(stamp,
                                np.array([p.x, p.y, p.z]), np.array([v.x, v.y]),
                                wall=time.monotonic())

    def _on_zmp_reference(self, data: bytes) -> None:
        """A planned ZMP, kept as its bytes for the CoP to be compared with."""
        self.observed.zmp.see_plan(checks.header_stamp_ns(data), data)

    def _on_cop(self, msg: PointStamped) -> None:
        """The robot's measured centre of pressure."""
        self.observed.zmp.see_cop(checks.stamp_to_ns(msg.header.stamp), msg.point.x,
                                  msg.point.y)

    def _on_footsteps(self, data: bytes) -> None:
        """A plan, told by the CDR of its footsteps: its latency and its touchdown times."""
        stamp = checks.header_stamp_ns(data)
        if self._state_came is None:
            latency = self.now_ns() - stamp
        else:
            came = self._state_came.get(stamp)
            latency = time.monotonic_ns() - came if came is not None else None
        self.observed.see_plan(stamp, latency, paths.read_path(data).times_ns)

    def _on_markers(self, data: bytes) -> None:
        """Count a marker array."""
        self.observed.markers += 1

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        """The planner's status, among the others on /diagnostics."""
        self.observed.see_diagnostics(msg.status)

    def send_goal(self, x: float, y: float, frame: str, yaw: float = 0.0,
                  stamp_ns: int | None = None) -> None:
        """Publish the goal (x, y) [m] in ``frame``, facing ``yaw`` [rad] (stamped now)."""
        goal = PoseStamped()
        goal.header.frame_id = frame
        checks.set_stamp(goal.header.stamp, self.now_ns() if stamp_ns is None else stamp_ns)
        goal.pose.position.x, goal.pose.position.y = x, y
        goal.pose.orientation.z, goal.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        self.goal_pub.publish(goal)

    def send_push(self, vx: float, vy: float, frame: str, stamp_ns: int | None = None) -> None:
        """Publish a push: (vx, vy) [m/s] added to the robot's CoM velocity, at ``stamp_ns``.

        A lockstep robot applies it at its stamp (now by default).
        """
        push = Vector3Stamped()
        push.header.frame_id = frame
        checks.set_stamp(push.header.stamp, self.now_ns() if stamp_ns is None else stamp_ns)
        push.vector.x, push.vector.y = vx, vy
        self.push_pub.publish(push)

    def request_replan(self) -> Any:
        """Ask the planner to replan (a future of its std_srvs/Trigger answer)."""
        return self.replan_client.call_async(Trigger.Request())

    def set_paused(self, paused: bool) -> Any:
        """Pause or resume the lockstep robot (a future of the SetParameters answer)."""
        value = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=paused)
        return self.robot_parameters.call_async(
            SetParameters.Request(parameters=[Parameter(name='paused', value=value)]))
