# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The message code: checks, serialized paths, markers, diagnostics (no rclpy.init)."""

from __future__ import annotations

import dataclasses
import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from node_helpers import odometry, yaw_quaternion
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from visualization_msgs.msg import Marker

from bipedplan_ros.core.constants import FOOT_LENGTH, FOOT_THICKNESS, FOOT_WIDTH
from bipedplan_ros.online.params import PlannerParams
from bipedplan_ros.online.planner import Planner
from bipedplan_ros.ros.checks import (footholds_from_path, footholds_problem, goal_from_pose,
                                      goal_problem, header_stamp_ns, odometry_problem,
                                      set_stamp, stamp_problem, stamp_to_ns,
                                      state_from_odometry)
from bipedplan_ros.ros.diagnostics import (diagnostic_array, PERCENTILE_PERIOD,
                                           PlannerStatus, TimeWindow)
from bipedplan_ros.ros.markers import MarkerBuilder
from bipedplan_ros.ros.paths import CdrPath, read_path, ReferenceMessages, sample_plan

STAMP = 1_797_000_000_123_456_789


def _path(frame, stamps, xyz, yaws=None, pose_frames=None) -> Path:
    msg = Path()
    msg.header.frame_id = frame
    set_stamp(msg.header.stamp, STAMP)
    for i, (t, p) in enumerate(zip(stamps, xyz)):
        pose = PoseStamped()
        pose.header.frame_id = pose_frames[i] if pose_frames else frame
        set_stamp(pose.header.stamp, int(t))
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in p)
        q = yaw_quaternion(yaws[i]) if yaws is not None else (0.0, 0.0, 0.0, 1.0)
        o = pose.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in q)
        msg.poses.append(pose)
    return msg


@pytest.mark.parametrize('frame', ['world', 'w', 'odom', 'a_longer_frame'])
@pytest.mark.parametrize('count', [0, 1, 2, 3, 7, 130])
def test_cdr_path_is_the_serialized_path_message(frame, count) -> None:
    """The in-place CDR buffer deserializes to exactly the Path built field by field.

    With the same length as serialize_message, for any frame length and pose count (including
    growth past the initial capacity).
    """
    rng = np.random.default_rng(count)
    stamps = STAMP + np.sort(rng.integers(0, 5 * 10**9, count))
    xyz = rng.normal(size=(count, 3))
    yaws = rng.uniform(-3, 3, count)
    buffer = CdrPath(frame, capacity=4)
    for with_yaw in (False, True):
        buffer.write(STAMP, stamps, xyz, yaw=yaws if with_yaw else None)
        expected = _path(frame, stamps, xyz, yaws if with_yaw else None)
        data = buffer.data()
        assert len(data) == len(serialize_message(expected))
        assert deserialize_message(data, Path) == expected


def test_read_path_reads_what_serialize_message_writes() -> None:
    """read_path returns the stamps, positions and orientations of any serialized Path.

    Including poses with different frame lengths and an empty path.
    """
    rng = np.random.default_rng(1)
    for count, frames in [(0, None), (1, None), (2, None), (40, None),
                          (5, ['a', 'bb', 'world', 'c', 'longer_one'])]:
        stamps = STAMP + np.sort(rng.integers(0, 10**9, count))
        xyz = rng.normal(size=(count, 3))
        yaws = rng.uniform(-3, 3, count)
        msg = _path('world', stamps, xyz, yaws, frames)
        arrays = read_path(serialize_message(msg))
        assert arrays.stamp_ns == STAMP and arrays.frame_id == 'world'
        assert np.array_equal(arrays.times_ns, stamps)
        assert np.array_equal(arrays.positions, xyz.reshape(-1, 3))
        assert np.allclose(arrays.yaws, yaws)
        assert header_stamp_ns(serialize_message(msg)) == STAMP


@pytest.mark.parametrize('kwargs, reason', [
    ({}, None),
    ({'position': (math.nan, 0.0)}, 'non-finite CoM position'),
    ({'velocity': (0.0, math.inf)}, 'non-finite CoM velocity'),
    ({'position': (2e4, 0.0)}, 'absurd CoM position'),
    ({'velocity': (80.0, 0.0)}, 'absurd CoM velocity'),
    ({'frame': 'map'}, "frame 'map' is not world_frame 'world'"),
    ({'frame': ''}, "frame '' is not"),
    ({'orientation': (0.0, 0.0, 0.0, 0.0)}, 'norm 0'),
    ({'orientation': (1.0, 1.0, 0.0, 1.0)}, 'norm 1.73'),
    ({'orientation': (0.0, 0.0, math.nan, 1.0)}, 'non-finite orientation'),
])
def test_odometry_problem_names_what_is_wrong(kwargs, reason) -> None:
    """odometry_problem accepts a good state and names the fault of a bad one.

    None for a good state; a reason naming the fault for non-finite, absurd, wrong-frame and
    non-rotation states.
    """
    problem = odometry_problem(odometry(STAMP, **kwargs), 'world')
    if reason is None:
        assert problem is None
    else:
        assert reason in problem


def test_state_velocity_is_rotated_from_the_child_frame_into_the_world() -> None:
    """The twist is expressed in child_frame_id.

    A robot facing +y (yaw 90 degrees) moving forward at 1 m/s moves along +y in the world; the
    stamp and position are kept.
    """
    msg = odometry(STAMP, (0.3, -0.2), (1.0, 0.0), orientation=yaw_quaternion(math.pi / 2))
    state = state_from_odometry(msg)
    assert state.stamp_ns == STAMP and state.t == STAMP / 1e9
    assert np.allclose(state.position, [0.3, -0.2])
    assert np.allclose(state.velocity, [0.0, 1.0])
    tilted = odometry(STAMP, velocity=(0.0, 1.0), orientation=(0.0, 0.0, 0.0, 1.02))
    assert np.allclose(state_from_odometry(tilted).velocity, [0.0, 1.0])


def test_stamp_problem_refuses_older_stale_and_future_stamps() -> None:
    """A stamp older than the last state, older than state_timeout.

    Or ahead of the clock is refused with a reason; a fresh, newer one is accepted.
    """
    now = STAMP
    assert stamp_problem(now - 10**6, now - 2 * 10**6, now, 0.5) is None
    assert 'older than the last' in stamp_problem(now - 3 * 10**6, now - 10**6, now, 0.5)
    assert 'stale state' in stamp_problem(now - 6 * 10**8, None, now, 0.5)
    assert 'future' in stamp_problem(now + 2 * 10**9, None, now, 0.5)


def test_goal_and_footholds_are_read_with_their_headings() -> None:
    """A goal pose gives (x, y, yaw); a footstep Path gives (N, 2) positions and yaws.

    Bad frames, empty lists and non-finite values are refused with reasons.
    """
    goal = PoseStamped()
    goal.header.frame_id = 'world'
    goal.pose.position.x, goal.pose.position.y = 1.5, -0.5
    goal.pose.orientation.z, goal.pose.orientation.w = yaw_quaternion(0.7)[2:]
    assert goal_problem(goal, 'world') is None
    assert np.allclose(goal_from_pose(goal), (1.5, -0.5, 0.7))
    goal.header.frame_id = 'map'
    assert 'frame' in goal_problem(goal, 'world')

    steps = _path('world', [STAMP, STAMP], [(0.2, 0.1, 0.0), (0.4, -0.1, 0.0)], [0.0, 0.3])
    assert footholds_problem(steps, 'world') is None
    positions, yaws = footholds_from_path(steps)
    assert positions.shape == (2, 2) and np.allclose(yaws, [0.0, 0.3])
    assert 'no poses' in footholds_problem(_path('world', [], []), 'world')
    steps.poses[1].pose.position.x = math.nan
    assert 'foothold 1' in footholds_problem(steps, 'world')


def _plans() -> tuple:
    """A standing plan and a walking plan from the real planner."""
    planner = Planner(PlannerParams())
    t = STAMP / 1e9
    standing = planner.replan(t, np.zeros(2), np.zeros(2))
    planner.set_goal(1.0, 0.0, 0.0)
    walking = planner.replan(t + 0.01, np.zeros(2), np.zeros(2))
    return standing, walking


def test_a_nan_or_inf_anywhere_in_the_sampled_plan_is_found() -> None:
    """is_finite is False for one NaN or inf in any reference or footstep array.

    Or in the touchdown times (made integer nanoseconds, where a NaN would no longer show).
    """
    _, walking = _plans()
    assert sample_plan(walking, 0.04).is_finite()
    for name in ('zmp', 'com', 'dcm', 'foot_xy', 'foot_yaw'):
        for bad in (math.nan, math.inf, -math.inf):
            refs = sample_plan(walking, 0.04)
            refs = dataclasses.replace(refs, **{name: getattr(refs, name).copy()})
            getattr(refs, name).reshape(-1)[-1] = bad     # (a copy: the plan's stays)
            assert not refs.is_finite(), (name, bad)
    xy, yaw, times = walking.footstep_arrays()
    bad_times = times.copy()
    bad_times[0] = math.nan
    lost = dataclasses.replace(walking, _feet=(xy, yaw, bad_times))
    assert not sample_plan(lost, 0.04).is_finite()


def test_sample_plan_spaces_poses_exactly_and_starts_at_the_state() -> None:
    """Sampled references start at t0 with the measured CoM.

    Are spaced by exactly sample_period in integer nanoseconds, and the written paths carry
    absolute stamps.
    """
    _, walking = _plans()
    refs = sample_plan(walking, 0.04)
    assert refs.is_finite()
    assert refs.offsets_ns[0] == 0 and np.all(np.diff(refs.offsets_ns) == 40_000_000)
    assert np.allclose(refs.com[0], walking.position)
    assert len(refs.foot_xy) == len(walking.footsteps) > 0
    messages = ReferenceMessages('world')
    messages.write(STAMP, refs, 0.8)
    com = read_path(messages.com.data())
    assert com.stamp_ns == STAMP and com.times_ns[0] == STAMP
    assert np.all(com.positions[:, 2] == 0.8)
    feet = read_path(messages.footsteps.data())
    assert np.allclose(feet.yaws, refs.foot_yaw)
    assert np.array_equal(feet.times_ns, STAMP + refs.foot_offsets_ns)


def test_markers_have_stable_ids_two_foot_colours_red_when_not_capturable_and_deleteall() -> None:
    """Footprints are CUBEs coloured by side with ids 0..n-1, ZMP/CoM strips.

    A capture point sphere and a status text; a not-capturable plan turns sphere and text red; a
    plan with fewer markers than the last starts with DELETEALL.
    """
    from builtin_interfaces.msg import Time

    standing, walking = _plans()
    builder = MarkerBuilder('world')

    def markers(plan, stamp=Time()) -> list:
        return read_markers(builder.build(plan, sample_plan(plan, 0.04), stamp, 0.8))

    first = markers(walking, Time(sec=12, nanosec=345))
    assert first[0].action == Marker.ADD
    assert all(m.header.stamp.sec == 12 and m.header.stamp.nanosec == 345 for m in first)
    assert all(m.header.frame_id == 'world' for m in first)
    feet = [m for m in first if m.ns == 'footsteps']
    assert [m.id for m in feet] == list(range(len(walking.stance) + len(walking.footsteps)))
    assert all(m.type == Marker.CUBE for m in feet)
    for m, foot in zip(feet, walking.stance + walking.footsteps):
        assert (m.pose.position.x, m.pose.position.y) == tuple(foot.position[:2])
        assert m.pose.orientation.z == pytest.approx(math.sin(foot.yaw / 2), abs=1e-15)
        assert (m.scale.x, m.scale.y, m.scale.z) == (FOOT_LENGTH, FOOT_WIDTH, FOOT_THICKNESS)
        assert (m.color.b > 0.5) == (foot.side == 'left')
    assert [m.color.a for m in feet[:len(walking.stance)]] == [1.0] * len(walking.stance)
    colours = {m.color.b > 0.5 for m in feet}
    assert colours == {True, False}
    by_ns = {m.ns: m for m in first}
    assert by_ns['zmp'].type == Marker.LINE_STRIP and len(by_ns['zmp'].points) > 2
    assert by_ns['com'].points[0].z == 0.8
    assert by_ns['capture_point'].type == Marker.SPHERE
    assert by_ns['status'].type == Marker.TEXT_VIEW_FACING

    second = markers(standing)
    assert second[0].action == Marker.DELETEALL
    assert all(m.action == Marker.ADD for m in second[1:])

    lost = dataclasses.replace(standing, capturable=False, message='capture point out')
    third = markers(lost)
    by_ns = {m.ns: m for m in third}
    assert by_ns['capture_point'].color.r == 1.0 and by_ns['capture_point'].color.g < 0.2
    assert by_ns['status'].color.r == 1.0 and 'not capturable' in by_ns['status'].text


def read_markers(data: bytes) -> list:
    """The markers of serialized MarkerArray bytes, read back through rclpy.

    rclpy must serialise what it read to as many bytes, the same but for the padding (which Fast
    CDR leaves uninitialised), and read that back equal.
    """
    from rclpy.serialization import deserialize_message, serialize_message
    from visualization_msgs.msg import MarkerArray

    array = deserialize_message(data, MarkerArray)
    again = serialize_message(array)
    assert len(again) == len(data)
    assert deserialize_message(again, MarkerArray) == array
    return array.markers


def test_markers_serialise_like_rclpy_for_any_text_and_frame() -> None:
    """The hand-written CDR equals rclpy's serialisation.

    Whatever the string lengths (alignment) and the number of footprints.
    """
    from builtin_interfaces.msg import Time

    standing, walking = _plans()
    for frame in ('w', 'world', 'odom_frame_x'):
        builder = MarkerBuilder(frame)
        for plan in (walking, standing, walking):
            for message in ('', 'a', 'abc', 'abcdefg'):
                copy = dataclasses.replace(plan, message=message)
                read_markers(builder.build(copy, sample_plan(copy, 0.04), Time(sec=3), 0.8))


def test_diagnostic_array_holds_one_status_with_its_level_and_values() -> None:
    """diagnostic_array builds one DiagnosticStatus with the level byte, name, hardware id.

    Message and key/values given.
    """
    array = diagnostic_array(STAMP, 'planner_node: planner', 'ERROR', 'not capturable',
                             {'capturable': 'false'})
    status = array.status[0]
    assert status.level == b'\x02' and status.hardware_id == 'bipedplan'
    assert status.name == 'planner_node: planner' and status.message == 'not capturable'
    assert [(kv.key, kv.value) for kv in status.values] == [('capturable', 'false')]
    assert stamp_to_ns(array.header.stamp) == STAMP


def test_time_window_percentiles_are_made_up_to_date_once_the_durations_stop() -> None:
    """While durations come, the percentiles are those of up to PERCENTILE_PERIOD ago.

    (or half as many); the first report after a report period with none has those of all
    of them; the max is always of all. The window keeps the last ``size``.
    """
    window = TimeWindow(size=1000)
    assert window.figures(0) == (0.0, 0.0, 0.0)
    for k in range(100):
        window.add(1e-3)
    assert window.figures(1) == pytest.approx((1.0, 1.0, 1.0))
    for k in range(60):
        window.add(5e-3)
    p50, p99, worst = window.figures(2)          # (60 more of 100 is not double: kept)
    assert (p50, p99, worst) == pytest.approx((1.0, 1.0, 5.0))
    period_ns = int(PERCENTILE_PERIOD * 1e9)
    assert window.figures(3)[:2] == pytest.approx(          # (none since the last report)
        np.percentile([1.0] * 100 + [5.0] * 60, [50, 99]))
    window.add(2e-3)
    assert window.figures(4)[:2] == pytest.approx(np.percentile([1.0] * 100 + [5.0] * 60,
                                                                [50, 99]))
    window.add(2e-3)
    assert window.figures(3 + period_ns)[1] == pytest.approx(
        np.percentile([1.0] * 100 + [5.0] * 60 + [2.0] * 2, 99))
    for k in range(2000):
        window.add(0.5e-3)
    window.figures(4 + period_ns)
    assert window.figures(5 + period_ns) == pytest.approx((0.5, 0.5, 0.5))   # (the last 1000)


def test_status_reports_state_delays_and_response_times() -> None:
    """/diagnostics carries p50 / p99 / max [ms] of solve times, state delays, response times."""
    status = PlannerStatus()
    for k in range(200):
        status.record_solve(2e-5 * (k + 1))
        status.record_state(1e-4 * (k + 1), 3e-4)
    status.report(STAMP, 'n: planner', None, None, 0.5)
    values = {kv.key: kv.value for kv in
              status.report(STAMP + 1, 'n: planner', None, None, 0.5).status[0].values}
    assert float(values['solve_time_max_ms']) == pytest.approx(4.0)
    assert float(values['state_delay_p50_ms']) == pytest.approx(10.05)
    assert float(values['state_delay_p99_ms']) == pytest.approx(
        np.percentile(np.arange(1, 201) * 0.1, 99), abs=1e-3)
    assert float(values['state_delay_max_ms']) == pytest.approx(20.0)
    assert [float(values[f'response_time_{q}_ms']) for q in ('p50', 'p99', 'max')] == \
        pytest.approx([0.3] * 3)


@pytest.mark.parametrize('height', [0.8, np.float32(0.8), np.array(0.8), np.full(5, 0.8)])
def test_path_height_may_be_any_scalar_or_one_per_pose(height) -> None:
    """The height of the poses may be a float, a numpy scalar or 0-d array, or one per pose."""
    buffer = CdrPath('world')
    buffer.write(STAMP, STAMP + np.arange(5), np.zeros((5, 2)), height)
    np.testing.assert_allclose(read_path(buffer.data()).positions[:, 2], 0.8, rtol=1e-7)


def _walk_plans(**params) -> list:
    """The plans of a noisy, pushed walk to a goal 1.5 m ahead (replans every 10 ms)."""
    planner = Planner(PlannerParams(**params))
    rng = np.random.default_rng(3)
    t, x, v = STAMP / 1e9, np.zeros(2), np.zeros(2)
    plans = [planner.replan(t, x, v)]
    planner.set_goal(1.5, 0.1, 0.2)
    for k in range(300):
        plan = planner.replan(t, x + rng.normal(0, 0.002, 2), v + rng.normal(0, 0.02, 2))
        plans.append(plan)
        x, v = (np.array(a) for a in plan.propagate(t, plan.position, plan.velocity, t + 0.01))
        t += 0.01
        if k == 100:
            v = v + np.array([0.2, 0.1])           # a push
    return plans


@pytest.mark.parametrize('params', [
    {}, {'zmp_basis': 'step'}, {'state_filter_time': 0.03, 'omega_estimation_time': 1.0},
    {'swing_compensation': True}])
def test_sample_plan_in_one_call_is_evaluate_and_feet(params, monkeypatch) -> None:
    """sample_plan's compiled call (Plan.sample) gives what evaluate and feet give, bit for bit.

    On every plan of a noisy, pushed walk, with the plan's piece tables or without (made by the
    call), and it finds the same finiteness as is_finite; with swing compensation it does not
    apply (None: is_finite checks).
    """
    from bipedplan_ros.online.plan import Plan

    plans = _walk_plans(**params)
    compensated = sum(p.equivalent_zmp_x is not None for p in plans)
    assert (compensated > 200) == bool(params.get('swing_compensation')), compensated
    fused = []
    for plan in plans:
        for pieces in (plan._pieces, None):
            copy = dataclasses.replace(plan, _pieces=pieces)
            fused.append(sample_plan(copy, 0.04))
    monkeypatch.setattr(Plan, 'sample', lambda self, t: None)
    for k, refs in enumerate(fused):
        plan = plans[k // 2]
        expected = sample_plan(dataclasses.replace(plan, _pieces=None), 0.04)
        assert expected.sampled_finite is None
        if plan.equivalent_zmp_x is not None:
            assert refs.sampled_finite is None
            continue
        assert refs.sampled_finite is True and refs.is_finite()
        for f in dataclasses.fields(refs):
            got, want = getattr(refs, f.name), getattr(expected, f.name)
            if f.name == 'sampled_finite':
                continue
            if isinstance(want, np.ndarray):
                assert got.dtype == want.dtype and np.array_equal(got, want), (k, f.name)
            else:
                assert got == want, (k, f.name)


def test_sample_plan_in_one_call_finds_a_nan() -> None:
    """A NaN in a plan's ZMP or footholds, or its touchdown times, is found while sampling."""
    _, walking = _plans()
    xy, yaw, times = walking.footstep_arrays()
    for feet in ((xy, yaw, np.where(np.arange(len(times)) == 1, math.nan, times)),
                 (np.where(xy == xy[1, 0], math.inf, xy), yaw, times),
                 (xy, np.full_like(yaw, math.nan), times)):
        lost = dataclasses.replace(walking, _feet=feet)
        refs = sample_plan(lost, 0.04)
        assert refs.sampled_finite is False and not refs.is_finite()
    values = walking.zmp_values.copy()
    values[-1, 0] = math.nan
    refs = sample_plan(dataclasses.replace(walking, zmp_values=values, _pieces=None), 0.04)
    assert refs.sampled_finite is False and not refs.is_finite()


def test_cdr_path_refuses_positions_of_another_length() -> None:
    """A Path whose positions, heights or headings do not match its stamps is a ValueError.

    (The compiled write reads them without bounds checks: it must not be called with them.)
    """
    buffer = CdrPath('world', capacity=4)
    stamps = STAMP + np.arange(5)
    with pytest.raises(ValueError, match='5 pose stamps got 4 positions'):
        buffer.write(STAMP, stamps, np.zeros((4, 2)))
    with pytest.raises(ValueError, match='3 heights'):
        buffer.write(STAMP, stamps, np.zeros((5, 2)), z=np.zeros(3))
    with pytest.raises(ValueError, match='6 headings'):
        buffer.write(STAMP, stamps, np.zeros((5, 2)), yaw=np.zeros(6))
    buffer.write(STAMP, stamps, np.ones((5, 3)))
    assert np.array_equal(read_path(buffer.data()).positions, np.ones((5, 3)))


@pytest.mark.parametrize('frames', [('world', 'base'), ('', ''), ('w', 'a_long_child_frame'),
                                    ('odom', 'b'), ('abc', 'abcd')])
def test_read_odometry_reads_what_rclpy_serializes(frames) -> None:
    """read_odometry gives the stamp, frames, pose and linear velocity of rclpy's bytes.

    For frames of every alignment, and the checks find the same in it as in the message; other
    bytes are a ValueError.
    """
    from nav_msgs.msg import Odometry

    from bipedplan_ros.ros.odometry import read_odometry

    rng = np.random.default_rng(len(frames[0]) + 7 * len(frames[1]))
    for _ in range(20):
        msg = odometry(STAMP + int(rng.integers(0, 10**12)), rng.normal(size=3),
                       rng.normal(size=3), frame=frames[0])
        msg.child_frame_id = frames[1]
        msg.pose.covariance = list(rng.normal(size=36))
        msg.twist.twist.angular.z = float(rng.normal())
        q = rng.normal(size=4)
        o = msg.pose.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in q / np.linalg.norm(q))
        read = read_odometry(serialize_message(msg))
        assert read.header.frame_id == msg.header.frame_id and read.child_frame_id == frames[1]
        assert stamp_to_ns(read.header.stamp) == stamp_to_ns(msg.header.stamp)
        for ours, theirs in ((read.pose.pose.position, msg.pose.pose.position),
                             (read.pose.pose.orientation, msg.pose.pose.orientation),
                             (read.twist.twist.linear, msg.twist.twist.linear)):
            assert all(getattr(ours, a) == getattr(theirs, a) for a in ours._fields)
        assert odometry_problem(read, 'world') == odometry_problem(msg, 'world')
        if odometry_problem(msg, frames[0]) is None:
            a, b = state_from_odometry(read), state_from_odometry(msg)
            assert a.stamp_ns == b.stamp_ns and a.frame_id == b.frame_id
            assert np.array_equal(a.position, b.position)
            assert np.array_equal(a.velocity, b.velocity)
    data = serialize_message(msg)
    for bad in (data[:40], data[:-8], b'\x00\x00' + data[2:], data[:12] + b'\xff' * 8):
        with pytest.raises(ValueError):
            read_odometry(bad)
    assert read_odometry(serialize_message(Odometry())).header.frame_id == ''


def test_planner_node_reads_com_state_bytes_or_says_what_is_wrong() -> None:
    """The node's com_state bytes: read_odometry's, rclpy's where that fails, None for garbage."""
    from bipedplan_ros.ros.odometry import OdometryFields
    from bipedplan_ros.ros.planner_node import _odometry

    msg = odometry(STAMP, (0.1, 0.2), (0.3, 0.4))
    data = serialize_message(msg)
    read = _odometry(data)
    assert isinstance(read, OdometryFields) and read.pose.pose.position.x == 0.1
    assert _odometry(msg) is msg
    assert _odometry(b'\x00\x01\x00\x00garbage') is None
    assert _odometry(b'') is None
