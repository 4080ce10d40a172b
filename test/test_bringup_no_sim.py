# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``bringup --no-sim --namespace NS --ros-args ...``: planner and recorder beside a robot.

The test process is the "real robot": it publishes the CoM state that bringup's planner
plans from, under the remapped name the ROS arguments give.
"""

from __future__ import annotations

import json
import subprocess
import sys

from nav_msgs.msg import Odometry
from node_helpers import odometry, Probe
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy

from bipedplan_ros.ros.bag import read_metadata
from bipedplan_ros.tools.bringup import DEFAULT_DURATION, DEFAULT_GOAL, parse_args
from bipedplan_ros.tools.bringup.processes import child_commands

NAMESPACE = '/bringup_r1'
#: The robot's CoM state topic, which bringup's nodes are remapped to (relative).
STATE_TOPIC = 'robot_com'
DURATION = 6.0


def test_bringup_without_sim_plans_for_an_external_robot_in_a_namespace(tmp_path) -> None:
    """bringup --no-sim --namespace starts planner and recorder only, in the namespace.

    With the ROS arguments it was given (a remap of com_state): the planner answers the external
    robot's states, bringup sees its status, sends the goal asked for and no push, and the bag
    holds the namespaced topics.
    """
    summary_path, bag = tmp_path / 'summary.json', tmp_path / 'bag'
    command = [sys.executable, '-m', 'bipedplan_ros.tools.bringup', '--no-sim',
               '--namespace', NAMESPACE.strip('/'), '--duration', str(DURATION),
               '--goal', '0.4,0.0', '--quiet', '--bag', str(bag),
               '--summary-json', str(summary_path), '--log-dir', str(tmp_path / 'logs'),
               '--ros-args', '-r', f'com_state:={STATE_TOPIC}']
    probe = Probe('external_robot', namespace=NAMESPACE)
    publisher = probe.node.create_publisher(
        Odometry, STATE_TOPIC, QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    with open(tmp_path / 'bringup.log', 'wb') as log:
        run = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
    try:
        probe.spin_until(lambda: run.poll() is not None, 90.0,
                         every=lambda: publisher.publish(odometry(probe.now_ns(), (0.1, 0.0))))
    finally:
        probe.close()
        if run.poll() is None:
            run.kill()
        run.wait(10.0)
    output = (tmp_path / 'bringup.log').read_text()
    assert run.returncode == 0, output
    summary = json.loads(summary_path.read_text())
    assert set(summary['stopped']) == {'planner_node', 'recorder'}, summary['stopped']
    assert summary['crashed'] == [] and summary['pushes'] == []
    assert summary['goal'] == [0.4, 0.0] and summary['final_com'] == [0.1, 0.0]
    assert summary['latency_ms']['n'] > 10, output
    assert summary['last_status'] is not None, output    # '/bringup_r1/planner_node: planner'
    assert summary['states_received'] > 10
    topics = {t['topic_metadata']['name']
              for t in read_metadata(str(bag))['topics_with_message_count']}
    assert {f'{NAMESPACE}/zmp_reference', f'{NAMESPACE}/footsteps',
            f'{NAMESPACE}/{STATE_TOPIC}', '/diagnostics'} <= topics, topics
    assert f'{NAMESPACE}/com_state' not in topics


def test_ros_args_namespace_and_no_sim_on_the_command_line(capsys) -> None:
    """What follows --ros-args goes to every node after --namespace's remap.

    --no-sim means no push, no goal unless asked and no end unless --duration; a push with --no-sim
    and a bad namespace are refused.
    """
    args = parse_args(['--no-sim', '--namespace', 'r1', '--ros-args', '-r', 'a:=b'])
    assert args.ros_args == ['-r', '__ns:=/r1', '-r', 'a:=b']
    assert args.push == [] and args.goal is None and args.duration == float('inf')
    args = parse_args(['--duration', '3'])
    assert args.ros_args == [] and args.goal == DEFAULT_GOAL and args.duration == 3.0
    assert parse_args([]).duration == DEFAULT_DURATION
    for bad in (['--no-sim', '--push', '0.1,0@1'], ['--namespace', 'r-1']):
        with pytest.raises(SystemExit):
            parse_args(bad)
    assert 'not with --no-sim' in capsys.readouterr().err


def test_child_commands_pass_the_ros_args_to_every_node_and_skip_the_robot() -> None:
    """Each child command ends with the ROS arguments.

    Without the robot only the planner and the recorder are started.
    """
    ros_args = ['-r', '__ns:=/r1']
    commands = dict(child_commands('planner.yaml', {}, 'world', 500.0, 'bag', ros_args))
    assert set(commands) == {'planner_node', 'sim_node', 'recorder'}
    assert all(command[-2:] == ros_args for command in commands.values())
    assert commands['recorder'][-3] == '--ros-args'
    commands = dict(child_commands('planner.yaml', {}, 'world', 500.0, 'bag', ros_args,
                                   sim=False))
    assert set(commands) == {'planner_node', 'recorder'}
