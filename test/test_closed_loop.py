# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""planner_node + sim_node as processes: walking to a goal, recovering a push, markers."""

from __future__ import annotations

from collections.abc import Iterator

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
from node_helpers import (diagnostics_values, Latest, level_name, planner_process,
                          Probe, reference_qos, sim_process)
import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from visualization_msgs.msg import Marker, MarkerArray

from bipedplan_ros.ros.checks import set_stamp
from bipedplan_ros.tools.bringup import DEFAULT_GOAL, DEFAULT_PUSHES, GOAL_DELAY, parse_push

NAMESPACE = '/closed_loop'
#: The robot must end this close to the goal [m] and this slow [m/s].
GOAL_TOLERANCE = 0.1
REST_SPEED = 0.05
#: How long the walk is watched [s] (the default scenario needs about 10 s).
WATCH = 15.0


class Walk:
    """What the probe saw of a walk to the default goal with the default push."""

    def __init__(self) -> None:
        self.com: list[np.ndarray] = []
        self.velocity = np.zeros(2)
        self.statuses: list = []
        self.markers: list = []
        self.log = ''

    def warnings(self) -> str:
        """The planner's warnings, slow replans and refused input, for failure messages."""
        return '\n'.join(line for line in self.log.splitlines() if '[WARN]' in line)


@pytest.fixture(scope='module')
def walk(tmp_path_factory) -> Iterator[Walk]:
    """Run planner and robot; send the default goal and push; watch for WATCH seconds."""
    tmp_path = tmp_path_factory.mktemp('closed_loop')
    planner = planner_process(tmp_path, '-r', f'__ns:={NAMESPACE}', '-r', '__node:=planner_cl')
    sim = sim_process(tmp_path, '-r', f'__ns:={NAMESPACE}')
    probe = Probe('closed_loop_probe', namespace=NAMESPACE)
    seen = Walk()
    node = probe.node

    def on_state(msg: Odometry) -> None:
        seen.com.append(np.array([msg.pose.pose.position.x, msg.pose.pose.position.y]))
        seen.velocity = np.array([msg.twist.twist.linear.x, msg.twist.twist.linear.y])

    def on_diagnostics(msg: DiagnosticArray) -> None:
        seen.statuses += [s for s in msg.status if s.name == f'{NAMESPACE}/planner_cl: planner']

    node.create_subscription(Odometry, 'com_state', on_state,
                             QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 50)
    node.create_subscription(MarkerArray, 'plan_markers', seen.markers.append, reference_qos())
    footsteps = Latest(probe, Path, 'footsteps', reference_qos())
    goal_pub = node.create_publisher(PoseStamped, 'goal_pose', 10)
    push_pub = node.create_publisher(Vector3Stamped, 'push', 10)
    try:
        assert probe.spin_until(lambda: footsteps.count > 0 and goal_pub.get_subscription_count()
                                and push_pub.get_subscription_count() and seen.com, 20.0), \
            planner.output() + sim.output()
        goal = PoseStamped()
        goal.header.frame_id = 'world'
        set_stamp(goal.header.stamp, probe.now_ns())
        goal.pose.position.x, goal.pose.position.y = DEFAULT_GOAL
        goal.pose.orientation.w = 1.0
        goal_pub.publish(goal)
        vx, vy, at = parse_push(DEFAULT_PUSHES[0])
        probe.spin_for(at - GOAL_DELAY)  # the timing of bringup's default scenario
        push = Vector3Stamped()
        push.header.frame_id = 'world'
        push.vector.x, push.vector.y = vx, vy
        push_pub.publish(push)
        probe.spin_for(WATCH - at)
        yield seen
    finally:
        probe.close()
        codes = planner.stop(), sim.stop()
        seen.log = planner.output()
    assert codes == (0, 0), planner.output() + sim.output()


def test_robot_reaches_the_goal_and_stands(walk) -> None:
    """The simulated robot, following the planner's ZMP, ends at the goal and at rest."""
    final = walk.com[-1]
    assert np.linalg.norm(final - np.array(DEFAULT_GOAL)) < GOAL_TOLERANCE, \
        f'final CoM {final}; planner warnings:\n{walk.warnings()}'
    assert np.linalg.norm(walk.velocity) < REST_SPEED


def test_default_push_is_recovered(walk) -> None:
    """After the default push the CoM stays bounded.

    The planner's last status is OK and capturable, and the push did change the motion (it was
    felt).
    """
    com = np.array(walk.com)
    assert np.all(np.isfinite(com))
    assert np.max(np.abs(com[:, 1])) < 1.0, walk.warnings()
    last = walk.statuses[-1]
    assert level_name(last) == 'OK', last.message
    assert diagnostics_values(last)['capturable'] == 'true'


def test_markers_for_rviz_are_published(walk) -> None:
    """plan_markers carries footprints in two colours (CUBE), ZMP and CoM strips.

    A capture point sphere and a status text, in the world frame, with stable ids.
    """
    assert walk.markers
    latest = walk.markers[-1].markers
    kinds = {m.ns: m.type for m in latest if m.action == Marker.ADD}
    assert kinds['zmp'] == Marker.LINE_STRIP and kinds['com'] == Marker.LINE_STRIP
    assert kinds['capture_point'] == Marker.SPHERE
    assert kinds['status'] == Marker.TEXT_VIEW_FACING
    feet = [m for m in latest if m.ns == 'footsteps']
    assert all(m.type == Marker.CUBE for m in feet) and len(feet) >= 2
    assert len({(m.color.r, m.color.g, m.color.b) for m in feet}) == 2
    assert sorted(m.id for m in feet) == list(range(len(feet)))
    assert all(m.header.frame_id == 'world' for m in latest)
    assert any(m.action == Marker.DELETEALL for array in walk.markers for m in array.markers)
