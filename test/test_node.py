# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""planner_node across processes, over DDS: references, services, parameters, inputs, names.

One planner process serves the module, started in the namespace ``/node_test`` with its
node renamed and ``com_state`` remapped to ``odom`` — so every test also proves that names
are relative and remappable. The test process talks to it through a probe node.
"""

from __future__ import annotations

import math
import re
from typing import Any, Iterator

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from node_helpers import (diagnostics_values, finite, Latest, level_name, planner_process,
                          PlannerSession, Probe, reference_qos, REFERENCES, yaw_quaternion)
import numpy as np
import pytest

from bipedplan_ros.online.params import PlannerParams
from bipedplan_ros.ros.checks import set_stamp

NAMESPACE = '/node_test'
NODE = 'planner_nt'
DEFAULTS = PlannerParams()


class Session(PlannerSession):
    """The planner process (its state topic remapped) and the probe."""

    def __init__(self, tmp_path) -> None:
        super().__init__(planner_process(tmp_path, '-r', f'__ns:={NAMESPACE}', '-r',
                                         f'__node:={NODE}', '-r', 'com_state:=odom'),
                         NAMESPACE, NODE, 'node_test_probe', state_topic='odom')
        self.wait_connected(20.0)


@pytest.fixture(scope='module')
def session(tmp_path_factory) -> Iterator[Any]:
    """A planner process and a probe for the whole module."""
    s = Session(tmp_path_factory.mktemp('node'))
    yield s
    assert s.close() == 0, s.planner.output()


@pytest.fixture
def fresh(session) -> Any:
    """The session with the planner reset to standing, the CoM between its feet.

    (Wherever the tests before walked them: positions below are relative to
    ``fresh.position``.)
    """
    session.settle()
    return session


def test_state_yields_references_stamped_with_it_starting_at_the_measured_com(fresh) -> None:
    """A com_state from this process yields all four references in the planner's process.

    Stamped with the state's stamp, whose first pose is the measured CoM (and its capture point),
    spaced by sample_period, with z = 0 for ZMP and capture point and com_height for the CoM.
    """
    position, velocity = fresh.position + (0.01, -0.015), (0.02, 0.01)
    stamp = fresh.plan_from_state(position, velocity)
    com = fresh.refs['com_reference'].path(stamp)
    zmp = fresh.refs['zmp_reference'].path(stamp)
    dcm = fresh.refs['dcm_reference'].path(stamp)
    for path in (com, zmp, dcm):
        assert path.stamp_ns == stamp
        assert path.frame_id == 'world'
        assert path.times_ns[0] == stamp
        assert np.allclose(np.diff(path.times_ns), DEFAULTS.sample_period * 1e9, atol=2)
        assert finite(path.positions)
    assert np.allclose(com.positions[0, :2], position, atol=1e-9)
    assert np.allclose(com.positions[:, 2], DEFAULTS.com_height)
    omega = math.sqrt(DEFAULTS.gravity / DEFAULTS.com_height)
    assert np.allclose(dcm.positions[0, :2], np.add(position, np.divide(velocity, omega)),
                       atol=1e-9)
    assert np.all(zmp.positions[:, 2] == 0.0) and np.all(dcm.positions[:, 2] == 0.0)


STEP_LENGTHS = re.compile(r'\(([+-]\d+\.\d+), ([+-]\d+\.\d+)\)')


def test_replan_gives_the_step_lengths_and_reset_drops_goal_and_plan(fresh) -> None:
    """`replan` answers with the step lengths it published; `reset` leaves nothing to walk.

    Walking to a goal, the `replan` message lists the step increments of the footholds it
    publishes (along and across, each in its foothold's frame); `reset` answers "reset;
    standing" and publishes no footholds, and states after it, past the touchdown the walk
    had planned, plan no walk: the goal is gone.
    """
    fresh.plan_from_state()
    goal = PoseStamped()
    goal.header.frame_id = 'world'
    set_stamp(goal.header.stamp, fresh.probe.now_ns())
    goal.pose.position.x, goal.pose.position.y = fresh.position + (1.0, 0.0)
    goal.pose.orientation.w = 1.0
    fresh.goal_pub.publish(goal)
    first = _walk_plan(fresh)
    footsteps = fresh.refs['footsteps']
    count = footsteps.count
    response = fresh.probe.trigger('replan')
    assert response.success and response.message.startswith('step lengths ('), response
    assert fresh.probe.spin_until(lambda: footsteps.count > count, 5.0)
    published = footsteps.path()
    lengths = np.array(STEP_LENGTHS.findall(response.message), dtype=float)
    assert 2 <= len(lengths) <= len(published.times_ns)
    for k in range(1, len(lengths)):
        c, s = math.cos(published.yaws[k]), math.sin(published.yaws[k])
        d = published.positions[k, :2] - published.positions[k - 1, :2]
        along, across = c * d[0] + s * d[1], c * d[1] - s * d[0]
        assert [along, across] == pytest.approx(lengths[k], abs=6e-4)
    assert np.abs(lengths[:, 0]).max() > 0.1          # (a walk, not steps in place)

    count = footsteps.count
    reset = fresh.probe.trigger('reset')
    assert reset.success and reset.message == 'reset; standing', reset
    assert fresh.probe.spin_until(lambda: footsteps.count > count, 5.0)
    assert len(footsteps.path().times_ns) == 0
    touchdown = int(first.times_ns[0])
    stamps: list[int] = []
    seen: list[int] = []

    def publish() -> None:
        stamps.append(fresh.publish_state())
        seen.append(len(footsteps.path().times_ns))

    assert fresh.probe.spin_until(
        lambda: any(fresh.answered(s) and s > touchdown + 0.2e9 for s in stamps), 10.0,
        every=publish, period=0.05), fresh.planner.output()
    assert max(seen) == 0 and len(footsteps.path().times_ns) == 0


def test_replan_refuses_a_stale_state_with_the_reason(fresh) -> None:
    """`replan` after state_timeout without states refuses, saying the state is stale."""
    stamp = fresh.plan_from_state()
    assert fresh.probe.trigger('replan').success
    assert fresh.probe.spin_until(
        lambda: fresh.probe.now_ns() - stamp > (DEFAULTS.state_timeout + 0.1) * 1e9, 5.0)
    stale = fresh.probe.trigger('replan')
    assert not stale.success and 'stale' in stale.message, stale


def test_parameter_changes_take_effect_and_bad_ones_are_refused_with_the_reason(fresh) -> None:
    """Through the standard parameter services.

    A new sample_period changes the pose spacing of the next references; an inconsistent width, an
    out-of-range height and an unknown basis are refused with their reasons and change nothing.
    """
    from rclpy.parameter import Parameter

    client = fresh.parameters()
    probe = fresh.probe
    try:
        result = probe.request(lambda: client.set_parameters(
            [Parameter('sample_period', value=0.02)]))
        assert result.results[0].successful, result.results[0].reason
        fresh.plan_from_state()
        spacing = np.diff(fresh.refs['com_reference'].path().times_ns)
        assert np.allclose(spacing, 0.02e9, atol=2)

        bad = [Parameter('min_step_width', value=0.5), Parameter('com_height', value=-1.0),
               Parameter('zmp_basis', value='quintic')]
        result = probe.request(lambda: client.set_parameters(bad))
        reasons = [r.reason for r in result.results]
        assert not any(r.successful for r in result.results)
        assert 'min_step_width' in reasons[0]
        assert 'com_height' in reasons[1] or 'range' in reasons[1]
        assert 'zmp_basis' in reasons[2]
        values = probe.request(lambda: client.get_parameters(
            ['min_step_width', 'com_height', 'zmp_basis', 'sample_period'])).values
        assert [v.double_value for v in values[:2]] == [DEFAULTS.min_step_width,
                                                        DEFAULTS.com_height]
        assert values[2].string_value == DEFAULTS.zmp_basis
        assert values[3].double_value == 0.02

        described = probe.request(lambda: client.describe_parameters(['com_height'])).descriptors
        assert described[0].description
        assert described[0].floating_point_range[0].from_value == 0.05
    finally:
        probe.request(lambda: client.set_parameters(
            [Parameter('sample_period', value=DEFAULTS.sample_period)]))


def _send_goal(session, ahead: float) -> int:
    """Publish a goal ``ahead`` [m] in x of the session's CoM, stamped now; return the stamp."""
    goal = PoseStamped()
    goal.header.frame_id = 'world'
    sent = session.probe.now_ns()
    set_stamp(goal.header.stamp, sent)
    goal.pose.position.x, goal.pose.position.y = session.position + (ahead, 0.0)
    goal.pose.orientation.w = 1.0
    session.goal_pub.publish(goal)
    return sent


def _walk_after(session, sent: int, timeout: float = 10.0) -> Any:
    """The footsteps of a walking plan from a state stamped after ``sent`` [ns], not the first.

    (A goal replans from the latest state at once: the references of that state come twice,
    standing then walking; those of the states after it once.)
    """
    footsteps = session.refs['footsteps']

    def walking() -> Any:
        stamps = [s for s in footsteps.by_stamp if s > sent and session.answered(s)
                  and len(footsteps.path(s).times_ns) > 0]
        return footsteps.path(stamps[-1]) if len(stamps) >= 2 else None

    found = session.probe.spin_until(walking, timeout, every=session.publish_state,
                                     period=0.05)
    assert found, session.planner.output()
    return found


def _walk_plan(session, timeout=10.0) -> Any:
    """States until the footsteps reference lists footholds; return them."""
    found = session.probe.spin_until(
        lambda: (session.refs['footsteps'].data is not None
                 and len(session.refs['footsteps'].path().times_ns) > 0
                 and session.refs['footsteps'].path()), timeout,
        every=session.publish_state, period=0.05)
    assert found, session.planner.output()
    return found


def test_goal_pose_produces_walking_toward_it(fresh) -> None:
    """A goal on goal_pose makes the planner publish footholds that advance toward it.

    Each stamped with a touchdown time after the state.
    """
    fresh.plan_from_state()
    goal = PoseStamped()
    goal.header.frame_id = 'world'
    set_stamp(goal.header.stamp, fresh.probe.now_ns())
    goal.pose.position.x, goal.pose.position.y = fresh.position + (1.0, 0.0)
    goal.pose.orientation.w = 1.0
    fresh.goal_pub.publish(goal)
    footsteps = _walk_plan(fresh)
    assert np.all(np.diff(footsteps.times_ns) > 0)
    assert footsteps.times_ns[0] > footsteps.stamp_ns
    x = footsteps.positions[:, 0]
    assert x[-1] > x[0] and x[-1] - fresh.position[0] > 0.5
    assert finite(footsteps.positions) and finite(footsteps.yaws)


def test_footstep_plan_produces_walking_on_the_given_footholds(fresh) -> None:
    """A footstep list on footstep_plan makes the planner step on those footholds in order.

    With the headings given.
    """
    fresh.plan_from_state()
    given = fresh.position + [(0.15, -0.1), (0.30, 0.1), (0.45, -0.1)]
    plan = Path()
    plan.header.frame_id = 'world'
    set_stamp(plan.header.stamp, fresh.probe.now_ns())
    for x, y in given:
        pose = PoseStamped()
        pose.header = plan.header
        pose.pose.position.x, pose.pose.position.y = x, y
        pose.pose.orientation.z, pose.pose.orientation.w = yaw_quaternion(0.0)[2:]
        plan.poses.append(pose)
    fresh.footsteps_pub.publish(plan)
    footsteps = _walk_plan(fresh)
    assert len(footsteps.times_ns) >= len(given)
    # From rest between the feet the first step widens (~0.12 m) to start the sideways
    # sway within the soles; the walk ends on the last foothold as given.
    planned = footsteps.positions[:len(given), :2]
    assert np.allclose(planned, given, atol=0.15)
    assert np.allclose(planned[-1], given[-1], atol=0.01)
    assert np.all(np.diff(footsteps.times_ns) > 0)


def test_bad_states_are_ignored_counted_and_reported_then_good_ones_plan_again(fresh) -> None:
    """A NaN state, a state in another frame and a garbage quaternion produce no references.

    /diagnostics reports WARN with the reason and counts them; a good state afterwards is planned
    from again.
    """
    fresh.plan_from_state()
    cases = [({'position': (math.nan, 0.0)}, 'non-finite'),
             ({'frame': 'map'}, "frame 'map'"),
             ({'orientation': (0.0, 0.0, 0.0, 0.0)}, 'quaternion')]
    for kwargs, reason in cases:
        fresh.statuses.clear()
        stamp = fresh.publish_state(**kwargs)
        status = fresh.probe.spin_until(
            lambda: next((s for s in fresh.statuses if reason in s.message), None), 5.0)
        assert status is not None, [s.message for s in fresh.statuses]
        assert level_name(status) == 'WARN'
        values = diagnostics_values(status)
        assert reason in values['last_error']
        assert int(values['states_rejected']) >= 1
        assert not any(stamp in fresh.refs[name].stamps for name in REFERENCES)
    fresh.plan_from_state()


def test_diagnostics_carry_the_contract_fields(fresh) -> None:
    """/diagnostics has one status named '<fully qualified node name>.

    Planner', with that name as hardware id, every key of the contract, and goes STALE when states
    stop.
    """
    fresh.plan_from_state()
    fresh.statuses.clear()
    status = fresh.probe.spin_until(lambda: fresh.statuses and fresh.statuses[-1], 3.0)
    assert status.hardware_id == f'{fresh.namespace}/{fresh.node_name}'
    keys = diagnostics_values(status)
    for key in ('solve_time_ms', 'capturability_margin_m', 'capturable', 'state_age_s',
                'last_error', 'states_received', 'states_rejected', 'plans_published'):
        assert key in keys
    for kind in ('solve_time', 'state_delay', 'response_time'):    # (of the states answered)
        p50, p99, worst = (float(keys[f'{kind}_{q}_ms']) for q in ('p50', 'p99', 'max'))
        assert 0.0 < p50 <= p99 <= worst < 1e4, (kind, p50, p99, worst)
    stale = fresh.probe.spin_until(
        lambda: next((s for s in fresh.statuses if level_name(s) == 'STALE'), None), 3.0)
    assert stale is not None and stale.message == 'stale state'


def test_names_are_relative_and_remappable(session) -> None:
    """Every topic and service of the contract lives in the node's namespace.

    com_state under its remapped name; only /diagnostics is absolute.
    """
    node = session.probe.node
    assert session.probe.spin_until(
        lambda: (NODE, NAMESPACE) in node.get_node_names_and_namespaces(), 10.0)
    topics = dict(node.get_topic_names_and_types())
    for name, kind in [('zmp_reference', 'nav_msgs/msg/Path'),
                       ('com_reference', 'nav_msgs/msg/Path'),
                       ('dcm_reference', 'nav_msgs/msg/Path'),
                       ('footsteps', 'nav_msgs/msg/Path'),
                       ('plan_markers', 'visualization_msgs/msg/MarkerArray'),
                       ('goal_pose', 'geometry_msgs/msg/PoseStamped'),
                       ('footstep_plan', 'nav_msgs/msg/Path'),
                       ('odom', 'nav_msgs/msg/Odometry')]:
        assert kind in topics.get(f'{NAMESPACE}/{name}', []), name
    assert 'diagnostic_msgs/msg/DiagnosticArray' in topics['/diagnostics']
    publishers = node.get_publisher_names_and_types_by_node(NODE, NAMESPACE)
    assert not any(name.startswith('/zmp_reference') for name, _ in publishers)
    services = dict(node.get_service_names_and_types())
    assert 'std_srvs/srv/Trigger' in services[f'{NAMESPACE}/replan']
    assert 'std_srvs/srv/Trigger' in services[f'{NAMESPACE}/reset']
    assert f'{NAMESPACE}/{NODE}/set_parameters' in services


def test_out_of_range_parameters_fail_at_start_up(tmp_path) -> None:
    """A parameter outside its declared range stops the node at start-up with the reason."""
    process = planner_process(tmp_path, '-p', 'com_height:=-1.0', '-r', '__node:=bad_planner',
                              name='bad')
    try:
        process.process.wait(30.0)
    finally:
        process.stop()
    assert process.process.returncode == 1
    assert 'com_height' in process.output()


def states_received(session) -> int:
    """The planner's states_received counter in its newest status (0 before any)."""
    if not session.statuses:
        return 0
    return int(diagnostics_values(session.statuses[-1]).get('states_received', '0') or 0)


def test_replan_on_state_false_plans_only_when_asked(fresh) -> None:
    """With replan_on_state false, states no longer yield new references.

    The replan service does, stamped with the latest state. (The state is known received from
    the planner's counter on /diagnostics, and known not planned from by the replan's
    references being the only ones of its stamp: the node's callbacks run one at a time and
    its publishers deliver in order.)
    """
    from rclpy.parameter import Parameter

    client = fresh.parameters()
    probe = fresh.probe
    fresh.plan_from_state()
    try:
        # (A state_timeout the status' one-second period cannot reach.)
        result = probe.request(lambda: client.set_parameters(
            [Parameter('replan_on_state', value=False), Parameter('state_timeout', value=5.0)]))
        assert all(r.successful for r in result.results)
        before = states_received(fresh)
        stamp = fresh.publish_state()
        assert probe.spin_until(lambda: states_received(fresh) > before, 5.0)
        assert stamp not in fresh.refs['com_reference'].stamps
        assert fresh.probe.trigger('replan').success
        assert probe.spin_until(lambda: fresh.answered(stamp), 5.0)
        assert fresh.refs['com_reference'].stamps.count(stamp) == 1
    finally:
        probe.request(lambda: client.set_parameters(
            [Parameter('replan_on_state', value=True),
             Parameter('state_timeout', value=DEFAULTS.state_timeout)]))


def test_params_file_values_are_loaded(tmp_path) -> None:
    """A --params-file section for the node's name sets its parameters at start-up.

    Over the package defaults given before it.
    """
    from rclpy.parameter_client import AsyncParameterClient

    override = tmp_path / 'override.yaml'
    override.write_text('planner_file:\n  ros__parameters:\n    sample_period: 0.05\n'
                        '    zmp_basis: step\n    horizon_steps: 3\n')
    process = planner_process(tmp_path, '-r', '__node:=planner_file', '--params-file',
                              str(override), name='file')
    probe = Probe('file_probe')
    try:
        client = AsyncParameterClient(probe.node, 'planner_file')
        assert client.wait_for_services(timeout_sec=20.0), process.output()
        values = probe.request(lambda: client.get_parameters(
            ['sample_period', 'zmp_basis', 'horizon_steps', 'com_height'])).values
        assert values[0].double_value == 0.05 and values[1].string_value == 'step'
        assert values[2].integer_value == 3 and values[3].double_value == DEFAULTS.com_height
    finally:
        probe.close()
        assert process.stop() == 0, process.output()


def test_parameters_set_at_run_time_shape_the_next_plans(fresh) -> None:
    """Walking parameters changed through SetParameters shape the plans that follow.

    With step_duration 0.6 s, nominal_step_length 0.15 m, com_height 0.9 m and swing_height
    0.08 m, a walk to a goal 1.2 m ahead publishes touchdowns 0.6 s apart, footholds 0.15 m
    ahead of each other, the CoM reference at 0.9 m and a swing-foot apex of 0.08 m.
    """
    from rclpy.parameter import Parameter

    changes = {'step_duration': 0.6, 'nominal_step_length': 0.15, 'com_height': 0.9,
               'swing_height': 0.08}
    client = fresh.parameters()
    probe = fresh.probe
    feet = {side: Latest(probe, Path, f'{side}_foot_reference', reference_qos())
            for side in ('left', 'right')}
    try:
        result = probe.request(lambda: client.set_parameters(
            [Parameter(name, value=value) for name, value in changes.items()]))
        assert all(r.successful for r in result.results), [r.reason for r in result.results]
        fresh.plan_from_state()
        sent = _send_goal(fresh, 1.2)
        footsteps = _walk_after(fresh, sent)
        stamp = footsteps.stamp_ns
        assert probe.spin_until(lambda: fresh.answered(stamp) and all(
            stamp in sole.by_stamp for sole in feet.values()), 5.0)
        steps = footsteps.positions[:, 0]
        assert np.diff(footsteps.times_ns)[:-1] == pytest.approx(0.6e9, abs=1e3)
        assert np.diff(steps)[1:-2] == pytest.approx(0.15, abs=2e-3)
        assert np.allclose(fresh.refs['com_reference'].path(stamp).positions[:, 2], 0.9)
        apex = max(sole.path(stamp).positions[:, 2].max() for sole in feet.values())
        assert apex == pytest.approx(0.08, abs=2e-3)
    finally:
        probe.request(lambda: client.set_parameters(
            [Parameter(name, value=getattr(DEFAULTS, name)) for name in changes]))
        fresh.probe.trigger('reset')


def test_parameters_are_strictly_typed_at_start_up_and_at_run_time(tmp_path, fresh) -> None:
    """An integer for a float parameter is refused, at start-up and through SetParameters.

    com_height:=1 stops the node at start-up naming the types; SetParameters with com_height
    1 (an int) is refused with the type, the value unchanged.
    """
    from rclpy.parameter import Parameter

    process = planner_process(tmp_path, '-p', 'com_height:=1', '-r', '__node:=typed_planner',
                              name='typed')
    try:
        process.process.wait(30.0)
    finally:
        process.stop()
    assert process.process.returncode == 1
    assert re.search(r'com_height.*INTEGER.*DOUBLE', process.output()), process.output()
    client = fresh.parameters()
    result = fresh.probe.request(lambda: client.set_parameters(
        [Parameter('com_height', value=1)]))
    assert not result.results[0].successful
    assert 'type' in result.results[0].reason.lower(), result.results[0].reason
    values = fresh.probe.request(lambda: client.get_parameters(['com_height'])).values
    assert values[0].double_value == DEFAULTS.com_height


def test_reference_paths_are_capped_at_20000_poses(fresh) -> None:
    """References hold at most MAX_POSES (20 000) poses, whatever the horizon.

    With a 1 ms sample_period and a 50-step horizon of 5 s steps: 20 000 poses 1 ms apart
    from the state's stamp, not the 250 s of samples.
    """
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from bipedplan_ros.ros.paths import MAX_POSES

    client = fresh.parameters()
    probe = fresh.probe
    changes = [Parameter('sample_period', value=0.001), Parameter('step_duration', value=5.0),
               Parameter('horizon_steps', value=50)]
    # (Every CoM reference, not only the newest: they are large and come fast.)
    coms = Latest(probe, Path, 'com_reference', QoSProfile(
        depth=50, reliability=ReliabilityPolicy.RELIABLE))
    try:
        result = probe.request(lambda: client.set_parameters(changes))
        assert all(r.successful for r in result.results), [r.reason for r in result.results]
        assert probe.spin_until(lambda: coms.count > 0, 10.0, every=fresh.publish_state,
                                period=0.05), 'the CoM subscription never matched'
        sent = _send_goal(fresh, 5.0)
        footsteps = _walk_after(fresh, sent, timeout=30.0)
        assert footsteps.times_ns[-1] - footsteps.stamp_ns > 30e9     # a long horizon
        com = probe.spin_until(lambda: coms.path(footsteps.stamp_ns), 10.0,
                               every=fresh.publish_state, period=0.05)
        assert com, 'no CoM reference of the walk'
        assert MAX_POSES == 20000 and len(com.times_ns) == MAX_POSES
        assert np.all(np.diff(com.times_ns) == 1_000_000)
        assert com.times_ns[0] == com.stamp_ns
    finally:
        probe.request(lambda: client.set_parameters(
            [Parameter(p.name, value=getattr(DEFAULTS, p.name)) for p in changes]))
        fresh.probe.trigger('reset')
