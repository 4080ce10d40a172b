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

from bipedplan_ros.core.constants import NS_PER_S
from bipedplan_ros.online.params import PlannerParams
from bipedplan_ros.ros.checks import set_stamp, stamp_to_ns
from bipedplan_ros.ros.paths import read_path
from bipedplan_ros.tools.bringup import DEFAULT_GOAL, DEFAULT_PUSHES, GOAL_DELAY, parse_push

NAMESPACE = '/closed_loop'
#: The robot must end this close to the goal [m] and this slow [m/s].
GOAL_TOLERANCE = 0.1
REST_SPEED = 0.05
#: How long the walk may take after the push [s] (the default scenario needs about 7 s).
WATCH = 12.0
#: The CoM stays this close to the straight line to the goal [m] (the gait sways +-6 cm,
#: the push adds ~3 cm) and this close to the goal along it (no overshoot).
LATERAL_BOUND = 0.15
OVERSHOOT_BOUND = 0.1
#: The step limits of the planner's defaults [m].
LIMITS = PlannerParams()


class Walk:
    """What the probe saw of a walk to the default goal with the default push."""

    def __init__(self) -> None:
        self.com: list[np.ndarray] = []
        self.velocity = np.zeros(2)
        self.states: list[tuple[int, np.ndarray, np.ndarray]] = []  # stamp, position, v
        self.statuses: list = []
        self.markers: list = []
        self.footsteps: list = []      # every footsteps Path (PathArrays)
        self.push_sent = 0             # [ns] the latest state's stamp when it was sent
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
        seen.states.append((stamp_to_ns(msg.header.stamp), seen.com[-1], seen.velocity))

    def on_footsteps(data: bytes) -> None:
        seen.footsteps.append(read_path(data))

    def state_after(stamp: int) -> bool:
        return bool(seen.states) and seen.states[-1][0] >= stamp

    def at_rest_at_the_goal() -> bool:
        return (len(seen.states) > 1 and np.linalg.norm(seen.velocity) < 0.5 * REST_SPEED
                and np.linalg.norm(seen.com[-1] - DEFAULT_GOAL) < 0.5 * GOAL_TOLERANCE)

    def on_diagnostics(msg: DiagnosticArray) -> None:
        seen.statuses += [s for s in msg.status if s.name == f'{NAMESPACE}/planner_cl: planner']

    node.create_subscription(Odometry, 'com_state', on_state,
                             QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 50)
    node.create_subscription(MarkerArray, 'plan_markers', seen.markers.append, reference_qos())
    footsteps = Latest(probe, Path, 'footsteps', reference_qos())
    node.create_subscription(Path, 'footsteps', on_footsteps, reference_qos(), raw=True)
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
        # The push comes (at - GOAL_DELAY) s of robot time after the goal (bringup's timing).
        push_at = seen.states[-1][0] + int((at - GOAL_DELAY) * NS_PER_S)
        assert probe.spin_until(lambda: state_after(push_at), 2 * at), sim.output()
        push = Vector3Stamped()
        push.header.frame_id = 'world'
        push.vector.x, push.vector.y = vx, vy
        seen.push_sent = seen.states[-1][0]
        push_pub.publish(push)
        probe.spin_until(at_rest_at_the_goal, WATCH)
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


def test_default_push_is_felt_and_recovered_within_bounds(walk) -> None:
    """The default push changes the robot's velocity by the push, and is recovered.

    Within half a second of sending it, consecutive states differ in velocity by the push
    (0.2, 0.1) m/s to 3 cm/s (the gait alone changes it by ~1 cm/s per state); the CoM then
    stays within 15 cm of the line to the goal and does not overshoot it by 10 cm; the
    planner's last status is OK and capturable.
    """
    vx, vy, _ = parse_push(DEFAULT_PUSHES[0])
    stamps = np.array([s[0] for s in walk.states])
    velocity = np.array([s[2] for s in walk.states])
    jumps = np.linalg.norm(np.diff(velocity, axis=0), axis=1)
    around = (stamps[1:] > walk.push_sent) & (stamps[1:] < walk.push_sent + 0.5 * NS_PER_S)
    assert around.any()
    k = int(np.flatnonzero(around)[np.argmax(jumps[around])])
    assert np.linalg.norm(velocity[k + 1] - velocity[k] - [vx, vy]) < 0.03, jumps[around]
    assert np.median(jumps) < 0.02
    com = np.array(walk.com)
    assert np.all(np.isfinite(com))
    assert np.max(np.abs(com[:, 1] - DEFAULT_GOAL[1])) < LATERAL_BOUND, walk.warnings()
    assert np.max(com[:, 0]) < DEFAULT_GOAL[0] + OVERSHOOT_BOUND, walk.warnings()
    last = walk.statuses[-1]
    assert level_name(last) == 'OK', last.message
    assert diagnostics_values(last)['capturable'] == 'true'


def test_published_footholds_are_steps_within_the_limits(walk) -> None:
    """Every published footsteps list is a walk of alternating feet within the step limits.

    Each foothold's increment from the one before, in its own frame: at most
    max_step_length along, across between min_step_width and max_step_width, to the side
    opposite the previous foothold's (the feet alternate and never cross).
    """
    assert len(walk.footsteps) > 100
    walking = [path for path in walk.footsteps if len(path.times_ns) >= 2]
    assert walking
    for path in walking:
        xy, yaws = path.positions[:, :2], path.yaws
        d = xy[1:] - xy[:-1]
        c, s = np.cos(yaws[1:]), np.sin(yaws[1:])
        along, across = c * d[:, 0] + s * d[:, 1], c * d[:, 1] - s * d[:, 0]
        assert np.all(np.abs(along) <= LIMITS.max_step_length + 1e-6), along
        assert np.all(np.abs(across) >= LIMITS.min_step_width - 1e-6), across
        assert np.all(np.abs(across) <= LIMITS.max_step_width + 1e-6), across
        assert np.all(np.sign(across[1:]) == -np.sign(across[:-1])), across
        assert np.all(np.diff(path.times_ns) >= LIMITS.min_step_duration * NS_PER_S - 1e3)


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
