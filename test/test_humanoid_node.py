# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""humanoid_sim and planner_node as two processes in lockstep.

The biped walks to a goal over the real topics, publishing its state, CoP, joints, clock
and status.
"""

from __future__ import annotations

from node_helpers import (Latest, module_command, NodeProcess, planner_process, Probe,
                          reference_qos)
import pytest

pytest.importorskip('mujoco')
pytest.importorskip('mink')
pytest.importorskip('rclpy')

NAMESPACE = '/humanoid'
START = 100.0        # [s] the robot's time at start
GOAL_X = 0.6         # [m]
NS = 1_000_000_000


def _humanoid_process(tmp_path, *ros_args: str) -> NodeProcess:
    return NodeProcess(module_command('ros.humanoid_sim', '--ros-args', *ros_args),
                       tmp_path / 'humanoid.log')


def test_humanoid_walks_to_a_goal_in_lockstep(tmp_path) -> None:
    """The lockstep humanoid walks 0.6 m to its goal on the topics and never falls.

    The planner runs on the robot's /clock; the robot publishes CoP, joints and
    diagnostics.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PointStamped, PoseStamped
    from nav_msgs.msg import Odometry, Path
    from sensor_msgs.msg import JointState

    planner = planner_process(tmp_path, '-r', f'__ns:={NAMESPACE}', '-p', 'use_sim_time:=true')
    humanoid = None
    probe = Probe('humanoid_probe', NAMESPACE)
    node = probe.node
    states: dict[int, tuple[float, float, str]] = {}
    statuses: list[tuple[str, str, dict[str, str]]] = []

    def on_state(msg: Odometry) -> None:
        p = msg.pose.pose.position
        states[msg.header.stamp.sec * NS + msg.header.stamp.nanosec] = (
            p.x, p.y, msg.header.frame_id)

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.endswith('humanoid_sim: humanoid'):
                statuses.append((status.level, status.message,
                                 {kv.key: kv.value for kv in status.values}))

    node.create_subscription(Odometry, 'com_state', on_state, 100)
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 50)
    cop = Latest(probe, PointStamped, 'measured_zmp', 10, raw=False)
    joints = Latest(probe, JointState, 'joint_states', 10, raw=False)
    feet = Latest(probe, Path, 'left_foot_reference', reference_qos())
    goal_pub = node.create_publisher(PoseStamped, 'goal_pose', 10)
    try:
        assert probe.spin_until(lambda: goal_pub.get_subscription_count() > 0, 30.0), \
            planner.output()
        goal = PoseStamped()
        goal.header.frame_id = 'world'
        goal.pose.position.x = GOAL_X
        goal.pose.orientation.w = 1.0
        goal_pub.publish(goal)
        assert 'no com_state' in probe.trigger('replan').message    # (the goal is in)
        humanoid = _humanoid_process(tmp_path, '-r', f'__ns:={NAMESPACE}',
                                     '-p', 'lockstep:=true', '-p', 'publish_clock:=true',
                                     '-p', f'initial_time:={START}')
        end = int((START + 5.0) * NS)
        assert probe.spin_until(lambda: states and max(states) >= end, 180.0), \
            planner.output() + humanoid.output()
        assert probe.spin_until(lambda: statuses, 5.0), humanoid.output()
    finally:
        probe.close()
        if humanoid is not None:
            assert humanoid.stop() == 0, humanoid.output()
        assert planner.stop() == 0, planner.output()
    last = states[max(states)]
    assert last[2] == 'world'
    assert abs(last[0] - GOAL_X) < 0.05 and abs(last[1]) < 0.05, last
    assert min(states) >= START * NS
    level, message, values = statuses[-1]
    assert message == 'standing' and level == b'\x00', statuses[-1]
    assert values['lockstep_timeouts'] == '0'
    assert float(values['real_time_factor']) > 0.0
    assert cop.count > 100 and joints.count > 10 and feet.count > 0
    assert len(joints.data.name) == 12 and len(joints.data.position) == 12
