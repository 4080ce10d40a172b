# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Simulated time: planner and robot on the robot's /clock in lockstep, use_sim_time at run time.

Each test remaps ``/clock`` (and ``/diagnostics``) into its own namespace, so that no other
clock on the domain (another test run's simulation) reaches these nodes.
"""

from __future__ import annotations

from typing import Any

from nav_msgs.msg import Odometry, Path
from node_helpers import (diagnostics_values, NodeProcess, planner_process, PlannerSession,
                          Probe, reference_qos, sim_process)
import numpy as np
from rclpy.duration import Duration
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from bipedplan_ros.ros.checks import set_stamp, stamp_to_ns
from bipedplan_ros.ros.paths import read_path

NS = 10**9
#: The robot's time at start, its period and how long a lockstep run lasts [s].
START = 100.0
SIM_RATE = 100.0
RUN = 5.0
#: A push in the lockstep runs, at a time of the robot's clock [s].
PUSH_AT, PUSH = START + 2.0, (0.15, -0.1)


class LockstepRun:
    """What one lockstep run published: footholds and CoM by state stamp, the statuses."""

    def __init__(self, probe: Probe, namespace: str) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        self.footholds: dict[int, np.ndarray] = {}
        self.com: dict[int, tuple[float, float]] = {}
        self.sim_status: dict[str, str] = {}
        self.planner_stamps: list[int] = []
        self._sim_status_name = f'{namespace}/sim_node: simulation'
        node = probe.node
        node.create_subscription(Path, 'footsteps', self._on_footsteps, reference_qos(),
                                 raw=True)
        node.create_subscription(Odometry, 'com_state', self._on_state, 100)
        node.create_subscription(DiagnosticArray, 'diagnostics', self._on_diagnostics, 50)

    def _on_footsteps(self, data: bytes) -> None:
        path = read_path(data)
        self.footholds[path.stamp_ns] = path.positions[:, :2].copy()

    def _on_state(self, msg: Odometry) -> None:
        p = msg.pose.pose.position
        self.com[stamp_to_ns(msg.header.stamp)] = (p.x, p.y)

    def _on_diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            if status.name == self._sim_status_name:
                self.sim_status = diagnostics_values(status)
            elif status.name.endswith('planner_node: planner'):
                self.planner_stamps.append(stamp_to_ns(msg.header.stamp))


def _send_goal(probe: Probe, planner: NodeProcess) -> None:
    """Send the goal (1.0, 0.2) to a planner that has no state yet, and know it is in."""
    from geometry_msgs.msg import PoseStamped

    goal_pub = probe.node.create_publisher(PoseStamped, 'goal_pose', 10)
    assert probe.spin_until(lambda: goal_pub.get_subscription_count() > 0, 30.0), \
        planner.output()
    goal = PoseStamped()
    goal.header.frame_id = 'world'
    goal.pose.position.x, goal.pose.position.y = 1.0, 0.2
    goal.pose.orientation.w = 1.0
    goal_pub.publish(goal)
    # Served by the same executor as the goal: once answered, the goal is in.
    assert 'no com_state' in probe.trigger('replan').message


def _push_and_resume(probe: Probe, sim: NodeProcess, namespace: str) -> None:
    """Send the paused robot a push stamped PUSH_AT on its clock (acknowledged), resume it."""
    from geometry_msgs.msg import Vector3Stamped
    from rclpy.parameter_client import AsyncParameterClient

    push_pub = probe.node.create_publisher(Vector3Stamped, 'push', 10)
    assert probe.spin_until(lambda: push_pub.get_subscription_count() > 0, 30.0), sim.output()
    push = Vector3Stamped()
    push.header.frame_id = 'world'
    set_stamp(push.header.stamp, int(PUSH_AT * NS))
    push.vector.x, push.vector.y = PUSH
    push_pub.publish(push)
    assert push_pub.wait_for_all_acked(Duration(seconds=10))
    client = AsyncParameterClient(probe.node, f'{namespace}/sim_node')
    assert client.wait_for_services(timeout_sec=10.0)
    resumed = probe.request(lambda: client.set_parameters(
        [Parameter('paused', value=False)])).results[0]
    assert resumed.successful, resumed.reason


def _lockstep_run(tmp_path, namespace: str) -> LockstepRun:
    """Planner on use_sim_time and robot in lockstep publishing /clock, as a scripted run.

    The goal before the robot starts, the robot started paused, a push stamped ahead on the
    robot's time, then resumed; RUN seconds of it.
    """
    remaps = ['-r', '/clock:=clock', '-r', '/diagnostics:=diagnostics']
    tag = namespace.replace('/', '_')
    planner = planner_process(tmp_path, '-r', f'__ns:={namespace}', '-p', 'use_sim_time:=true',
                              *remaps, name=f'planner{tag}')
    probe = Probe('lockstep_probe', namespace=namespace)
    run = LockstepRun(probe, namespace)
    sim = None
    try:
        _send_goal(probe, planner)
        sim = sim_process(tmp_path, '-r', f'__ns:={namespace}', *remaps,
                          '-p', 'lockstep:=true', '-p', 'publish_clock:=true',
                          '-p', f'initial_time:={START}', '-p', f'rate:={SIM_RATE}',
                          '-p', 'paused:=true', name=f'sim{tag}')
        _push_and_resume(probe, sim, namespace)
        end = int((START + RUN) * NS)
        assert probe.spin_until(lambda: run.com and max(run.com) >= end, 120.0), \
            planner.output() + sim.output()
        # A status of the robot from the end of the run (it reports once a second).
        assert probe.spin_until(
            lambda: float(run.sim_status.get('sim_time_s', 0.0)) >= START + RUN, 5.0)
    finally:
        probe.close()
        if sim is not None:
            assert sim.stop() == 0, sim.output()
        assert planner.stop() == 0, planner.output()
    assert 'push +0.150, -0.100 m/s at t=102.000 s' in sim.output(), sim.output()
    return run


def test_lockstep_closed_loop_on_the_robot_clock_is_deterministic(tmp_path) -> None:
    """Planner on use_sim_time and the lockstep robot's /clock walk, pushed, the same way twice.

    The same state stamps, CoM states and footholds, with no lockstep timeout.
    """
    first = _lockstep_run(tmp_path, '/simtime_a')
    second = _lockstep_run(tmp_path, '/simtime_b')
    period = int(NS / SIM_RATE)
    stamps = sorted(first.com)
    assert START * NS <= stamps[0] < (START + 1.0) * NS
    assert all((s - int(START * NS)) % period == 0 for s in stamps)   # the robot's periods
    end = int((START + RUN) * NS)
    # The probe may miss a message when it falls behind: compare what both runs saw.
    common = [s for s in stamps if s <= end and s in second.com]
    assert len(common) >= 0.5 * RUN * SIM_RATE
    assert all(second.com[s] == first.com[s] for s in common)
    planned = [s for s in sorted(first.footholds) if s <= end and s in second.footholds]
    assert len(planned) >= 50 and sum(s > PUSH_AT * NS for s in planned) >= 20
    assert all(np.array_equal(second.footholds[s], first.footholds[s]) for s in planned)
    # It walked toward the goal (1.0, 0.2), on footholds up to it.
    assert first.com[common[-1]][0] > 0.5
    assert max(f[:, 0].max() for f in first.footholds.values() if len(f)) > 0.8
    for run in (first, second):
        assert run.sim_status['lockstep_timeouts'] == '0', run.sim_status
        assert run.sim_status['pushes'] == '1'
        # The planner's /diagnostics are stamped on the robot's clock.
        assert run.planner_stamps and max(run.planner_stamps) < (START + RUN + 60) * NS


def _publish_clock(publisher, t_ns: int) -> None:
    """Publish ``t_ns`` [ns] on /clock."""
    msg = Clock()
    set_stamp(msg.clock, t_ns)
    publisher.publish(msg)


def test_use_sim_time_switched_at_run_time(tmp_path) -> None:
    """use_sim_time set at run time switches the planner's clock both ways.

    Set through the parameter service, states stamped on /clock are answered, then wall-clock ones
    again; a non-boolean value is refused with the reason.
    """
    namespace = '/simtime_switch'
    planner = planner_process(tmp_path, '-r', f'__ns:={namespace}', '-r', '/clock:=clock')
    session = PlannerSession(planner, namespace, 'planner_node', 'switch_probe')
    clock_pub = session.probe.node.create_publisher(Clock, 'clock', 10)
    sim_t = 50 * NS
    try:
        session.wait_connected()
        session.plan_from_state()                       # on the wall clock
        client = session.parameters()
        results = session.probe.request(lambda: client.set_parameters(
            [Parameter('use_sim_time', value=True)])).results
        assert results[0].successful, results[0].reason

        def on_sim_time() -> None:
            nonlocal sim_t
            sim_t += 20 * 10**6
            _publish_clock(clock_pub, sim_t)
            stamps.append(session.publish_state(stamp=sim_t))

        stamps: list[int] = []
        assert session.probe.spin_until(lambda: any(session.answered(s) for s in stamps),
                                        15.0, every=on_sim_time), planner.output()
        refused = session.probe.request(lambda: client.set_parameters(
            [Parameter('use_sim_time', value='yes')])).results[0]
        assert not refused.successful and 'BOOL' in refused.reason
        results = session.probe.request(lambda: client.set_parameters(
            [Parameter('use_sim_time', value=False)])).results
        assert results[0].successful, results[0].reason
        session.plan_from_state()                       # on the wall clock again
    finally:
        code = session.close()
    assert code == 0, planner.output()
    assert 'use_sim_time is now True' in planner.output()


def test_sim_node_follows_use_sim_time_switched_at_run_time(tmp_path) -> None:
    """The robot switched to use_sim_time at run time stamps its states on /clock.

    In real time, on the /clock it is given from then on (the jump is not integrated: it stays at
    rest).
    """
    from rclpy.parameter_client import AsyncParameterClient

    namespace = '/simtime_robot'
    sim: NodeProcess = sim_process(tmp_path, '-r', f'__ns:={namespace}', '-r', '/clock:=clock',
                                   '-p', 'rate:=100.0')
    probe = Probe('robot_clock_probe', namespace=namespace)
    states: list[tuple[int, float]] = []
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    probe.node.create_subscription(
        Odometry, 'com_state',
        lambda msg: states.append((stamp_to_ns(msg.header.stamp),
                                   msg.pose.pose.position.x)), best_effort)
    clock_pub = probe.node.create_publisher(Clock, 'clock', 10)
    sim_t = 50 * NS
    try:
        assert probe.spin_until(lambda: states, 30.0), sim.output()
        assert states[-1][0] > 10**18                   # wall clock
        client = AsyncParameterClient(probe.node, f'{namespace}/sim_node')
        assert client.wait_for_services(timeout_sec=10.0)
        results = probe.request(lambda: client.set_parameters(
            [Parameter('use_sim_time', value=True)])).results
        assert results[0].successful, results[0].reason

        def tick() -> None:
            nonlocal sim_t
            sim_t += 10 * 10**6
            _publish_clock(clock_pub, sim_t)

        assert probe.spin_until(lambda: states[-1][0] < 100 * NS and states[-1][0] > 50 * NS,
                                15.0, every=tick, period=0.01), sim.output()
        assert all(x == 0.0 for _, x in states)
    finally:
        probe.close()
        code = sim.stop()
    assert code == 0, sim.output()


def test_lockstep_gate_waits_resends_and_times_out_only_once_the_planner_is_up() -> None:
    """The gate opens when every topic's reference of the state waited for has come.

    Others' stamps do not count; it asks for resends meanwhile, and times out only after a
    reference was ever seen and never while held.
    """
    from bipedplan_ros.ros.lockstep import LockstepGate

    gate = LockstepGate(('zmp_reference', 'left'), timeout_ns=100, resend_ns=30)
    gate.wait_for(5, wall_ns=0)
    assert gate.due(10) is None and gate.due(30) == 'resend' and gate.due(1000) == 'resend'
    assert not gate.see('zmp_reference', 4) and not gate.see('zmp_reference', 5)
    assert gate.see('left', 5) and gate.due(2000) is None
    gate.wait_for(6, wall_ns=2000)
    gate.held = True
    assert gate.due(2500) == 'resend' and gate.timeouts == 0
    gate.held = False
    gate.restart(2500)
    assert gate.due(2550) == 'resend' and gate.due(2600) == 'timeout'
    assert gate.timeouts == 1 and gate.last_timeout_stamp_ns == 6
