# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""planner_node under bad input and faults, over DDS from this (second) process (issue 7).

One planner process serves the module in the namespace ``/robust``; the test process throws
bad states, goals, footstep lists and parameters at it, kills and restarts the processes
around it (a state publisher, the planner itself, a recorder), and checks the node's
answers on its topics, on ``/diagnostics`` and through its services — and that good input
afterwards plans again. Every reference message received during the module is checked to
be finite. Nothing of ROS is mocked.
"""

from __future__ import annotations

import math
import signal
from typing import Any, Iterator

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from node_helpers import (diagnostics_values, Latest, level_name, module_command, NodeProcess,
                          odometry, planner_process, PlannerSession, reference_qos, REFERENCES,
                          sim_process)
import numpy as np
import pytest

from bipedplan_ros.online.params import PlannerParams
from bipedplan_ros.ros.paths import read_path

NAMESPACE = '/robust'
NODE = 'planner_rb'
DEFAULTS = PlannerParams()
OMEGA = DEFAULTS.omega


class Session(PlannerSession):
    """The planner process (restartable), the probe, the statuses and markers seen.

    Also a check of every reference for non-finite numbers.
    """

    def __init__(self, tmp_path) -> None:
        self.tmp_path = tmp_path
        self.starts = 0
        super().__init__(self._start_planner(), NAMESPACE, NODE, 'robustness_probe')
        node = self.probe.node
        self.non_finite: list[str] = []
        self.references_seen = 0
        for name in REFERENCES:
            node.create_subscription(Path, name, self._check_finite, reference_qos(), raw=True)
        self.wait_connected()
        self.last_stamp = 0
        self.good_stamps: set[int] = set()

    def _start_planner(self) -> NodeProcess:
        self.starts += 1
        return planner_process(self.tmp_path, '-r', f'__ns:={NAMESPACE}', '-r',
                               f'__node:={NODE}', name=f'planner_{self.starts}')

    def restart_planner(self, kill: bool = True) -> None:
        """SIGKILL (or stop) the planner process and start a new one with the same name."""
        if kill:
            self.planner.process.send_signal(signal.SIGKILL)
            self.planner.process.wait(10.0)
        self.planner.stop()
        # (DDS keeps the dead planner's endpoints matched until their lease expires: the
        # new planner is known to be up once it answers a state.)
        self.planner = self._start_planner()

    def _check_finite(self, data: bytes) -> None:
        self.references_seen += 1
        path = read_path(data)
        if not (np.isfinite(path.positions).all() and np.isfinite(path.orientations).all()):
            self.non_finite.append(f'stamp {path.stamp_ns}')

    def reference_count(self) -> int:
        """Reference messages received so far, all four topics together."""
        return sum(self.refs[name].count for name in REFERENCES)

    def publish_state(self, position=None, velocity=(0.0, 0.0), stamp=None,
                      **kwargs) -> int:
        """Publish a com_state; return its stamp, the last good one kept.

        Stamped now unless ``stamp``; at the standing position unless ``position``.
        """
        stamp = super().publish_state(position, velocity, stamp, **kwargs)
        if 'frame' not in kwargs and 'orientation' not in kwargs:
            self.last_stamp = max(self.last_stamp, stamp)
            if position is None or np.isfinite(position).all():
                self.good_stamps.add(stamp)
        return stamp

    def references_since(self, counts: dict[str, int]) -> list[int]:
        """Stamps of the references received after ``counts`` (from :meth:`counts`)."""
        return [stamp for name in REFERENCES for stamp in self.refs[name].stamps[counts[name]:]]

    def counts(self) -> dict[str, int]:
        """How many messages of each reference were received so far."""
        return {name: len(self.refs[name].stamps) for name in REFERENCES}

    def planned_nothing_for(self, stamps: set[int], counts: dict[str, int]) -> bool:
        """Plan from a good state; then whether no reference since ``counts`` is for ``stamps``.

        And every one is of a good state this session published.

        Sound without waiting: the node handles states one after the other and each
        reference publisher delivers in order, so a reference for a state sent before the
        good one would have come before the good one's.
        """
        self.plan_from_state()
        since = self.references_since(counts)
        return not stamps & set(since) and set(since) <= self.good_stamps

    def wait_status(self, predicate, timeout=5.0, since=0) -> Any:
        """The first status (from index ``since``) satisfying ``predicate``, or None."""
        return self.probe.spin_until(
            lambda: next((s for s in self.statuses[since:] if predicate(s)), None), timeout)

    def alive(self) -> bool:
        """The planner process is still running."""
        return self.planner.process.poll() is None


@pytest.fixture(scope='module')
def session(tmp_path_factory) -> Iterator[Any]:
    """A planner process and a probe for the whole module."""
    s = Session(tmp_path_factory.mktemp('robust'))
    yield s
    assert s.close() == 0, s.planner.output()


@pytest.fixture
def fresh(session) -> Iterator[Any]:
    """The session with the planner reset and planning from a standing state at the origin."""
    assert session.alive(), session.planner.output()
    session.settle()
    yield session
    assert session.alive(), session.planner.output()


def text(status) -> str:
    """Message and last_error of a status (for failure messages)."""
    return f'{level_name(status)} {status.message} | ' \
        f'{diagnostics_values(status).get("last_error", "")}'


def reports(status, *reasons: str) -> bool:
    """The status is WARN or ERROR and its message gives one of ``reasons``."""
    return (level_name(status) in ('WARN', 'ERROR')
            and any(reason in status.message for reason in reasons))


def latest_rejected(session) -> int:
    """states_rejected of the newest status (0 before any)."""
    if not session.statuses:
        return 0
    return int(diagnostics_values(session.statuses[-1]).get('states_rejected', '0') or 0)


# ------------------------------------------------------------------------ bad states
BAD_STATES = {
    'nan_position': ({'position': (math.nan, 0.0)}, 'non-finite CoM position'),
    'inf_velocity': ({'velocity': (0.0, math.inf)}, 'non-finite CoM velocity'),
    'nan_height': ({'height': math.nan}, 'non-finite CoM position'),
    'absurd_position': ({'position': (1e6, 0.0)}, 'absurd CoM position'),
    'absurd_velocity': ({'velocity': (1e3, 0.0)}, 'absurd CoM velocity'),
    'wrong_frame': ({'frame': 'map'}, "frame 'map'"),
    'zero_quaternion': ({'orientation': (0.0, 0.0, 0.0, 0.0)}, 'quaternion has norm'),
    'garbage_quaternion': ({'orientation': (0.9, -3.0, 0.2, 7.0)}, 'quaternion has norm'),
    'nan_quaternion': ({'orientation': (0.0, 0.0, math.nan, 1.0)}, 'non-finite orientation'),
    'older_than_last': ({'stamp': -0.02}, 'older than the last one'),
    # newer than the last accepted state (1 s ago) but older than state_timeout:
    'stale_stamp': ({'stamp': -0.7, 'pause': 1.0}, 'stale state: stamp'),
    'future_stamp': ({'stamp': +5.0}, 'in the future'),
}


@pytest.mark.parametrize('case', sorted(BAD_STATES))
def test_bad_state_is_ignored_counted_reported_and_the_last_plan_stays(fresh, case) -> None:
    """A bad com_state yields no reference at all.

    Is counted in states_rejected and reported as WARN with its reason on /diagnostics; a good
    state afterwards plans.
    """
    kwargs, reason = BAD_STATES[case]
    kwargs = dict(kwargs)
    accepted = fresh.plan_from_state()
    before_rejected = latest_rejected(fresh)
    counts = fresh.counts()
    since = len(fresh.statuses)
    pause = kwargs.pop('pause', 0.0)       # (a state that old must be past the last one)
    assert fresh.probe.spin_until(lambda: fresh.probe.now_ns() >= accepted + pause * 1e9,
                                  pause + 5.0)
    stamp = fresh.probe.now_ns()
    if 'stamp' in kwargs:
        base = accepted if case == 'older_than_last' else stamp
        stamp = base + int(kwargs.pop('stamp') * 1e9)
    kwargs.setdefault('position', fresh.position)
    fresh.state_pub.publish(odometry(stamp, **kwargs))
    status = fresh.wait_status(lambda s: reports(s, reason), since=since)
    assert status is not None, [text(s) for s in fresh.statuses[since:]]
    assert reason in diagnostics_values(status)['last_error']
    assert int(diagnostics_values(status)['states_rejected']) >= before_rejected + 1
    assert fresh.planned_nothing_for({stamp}, counts), 'a reference was published for it'


def test_a_flood_of_bad_states_is_counted_and_good_states_plan_right_after(fresh) -> None:
    """Two hundred NaN states at 200 Hz are all ignored — no reference.

    Also counted in states_rejected (best effort may drop a few on the way); the next good state
    plans.
    """
    before_rejected = latest_rejected(fresh)
    counts = fresh.counts()
    bad: set[int] = set()

    def publish_bad() -> None:
        if len(bad) < 200:
            bad.add(fresh.publish_state(position=(math.nan, math.nan)))

    fresh.probe.spin_until(lambda: len(bad) >= 200, 10.0, every=publish_bad, period=0.005)
    # (A status comes on every change of what it reports and at least once a second.)
    counted = fresh.wait_status(
        lambda s: int(diagnostics_values(s).get('states_rejected', '0') or 0)
        >= before_rejected + 150, timeout=5.0)
    assert counted is not None, f'{latest_rejected(fresh) - before_rejected} of 200 counted'
    assert fresh.planned_nothing_for(bad, counts)


def test_stale_state_goes_stale_then_resumes_without_a_jump(fresh) -> None:
    """While walking, states stopping for longer than state_timeout turn the status STALE.

    The first good state afterwards (the robot having kept to the plan) resumes planning, and the
    new ZMP and CoM references at that instant continue the old ones.
    """
    goal = PoseStamped()
    goal.header.frame_id = 'world'
    goal.pose.position.x = fresh.position[0] + 3.0
    goal.pose.position.y = fresh.position[1]
    goal.pose.orientation.w = 1.0
    fresh.goal_pub.publish(goal)

    def on_plan(now_ns: int, com=None, dcm=None) -> tuple[np.ndarray, np.ndarray]:
        """CoM position and velocity at ``now_ns`` of a plan (default: the latest).

        As an ideal robot following it has them.
        """
        if com is None:
            # The latest plan whose CoM and capture point have both arrived (the four
            # references of one plan come as four messages).
            com_l, dcm_l = fresh.refs['com_reference'], fresh.refs['dcm_reference']
            stamp = next(s for s in reversed(list(com_l.by_stamp)) if s in dcm_l.by_stamp)
            com, dcm = com_l.path(stamp), dcm_l.path(stamp)
        t = (now_ns - com.times_ns[0]) / 1e9
        rel = (com.times_ns - com.times_ns[0]) / 1e9
        position = np.array([np.interp(t, rel, com.positions[:, i]) for i in range(2)])
        capture = np.array([np.interp(t, rel, dcm.positions[:, i]) for i in range(2)])
        return position, OMEGA * (capture - position)

    def follow() -> None:
        now = fresh.probe.now_ns()
        fresh.publish_state(*on_plan(now), stamp=now)

    fresh.probe.spin_until(lambda: False, 1.5, every=follow, period=0.02)
    steps = fresh.refs['footsteps'].path()
    assert len(steps.times_ns) > 0, 'not walking toward the goal'
    since = len(fresh.statuses)
    stale = fresh.wait_status(lambda s: level_name(s) == 'STALE', timeout=3.0, since=since)
    assert stale is not None, [text(s) for s in fresh.statuses[since:]]
    assert 'stale' in stale.message
    old_com = fresh.refs['com_reference'].path()   # the plan in force while stale
    old_dcm = fresh.refs['dcm_reference'].path(old_com.stamp_ns)
    old_zmp = fresh.refs['zmp_reference'].path(old_com.stamp_ns)

    resumed: list[int] = []

    def resume() -> None:
        now = fresh.probe.now_ns()
        resumed.append(now)
        fresh.publish_state(*on_plan(now, old_com, old_dcm), stamp=now)

    assert fresh.probe.spin_until(lambda: any(fresh.answered(s) for s in resumed), 5.0,
                                  every=resume, period=0.02), fresh.planner.output()
    stamp = next(s for s in resumed if fresh.answered(s))
    new_com = fresh.refs['com_reference'].path(stamp)
    new_zmp = fresh.refs['zmp_reference'].path(stamp)
    t = (stamp - old_com.times_ns[0]) / 1e9
    rel = (old_com.times_ns - old_com.times_ns[0]) / 1e9
    for new, old, tolerance in ((new_com, old_com, 0.005), (new_zmp, old_zmp, 0.02)):
        expected = [np.interp(t, rel, old.positions[:, i]) for i in range(2)]
        assert np.allclose(new.positions[0, :2], expected, atol=tolerance), (
            new.positions[0, :2], expected)
    ok = fresh.wait_status(lambda s: level_name(s) != 'STALE', timeout=3.0,
                           since=len(fresh.statuses))
    assert ok is not None
    fresh.probe.trigger('reset')


# ------------------------------------------------------------------ goals and footholds
def goal_pose(x, y, frame='world', orientation=(0.0, 0.0, 0.0, 1.0)) -> PoseStamped:
    """A goal_pose message."""
    goal = PoseStamped()
    goal.header.frame_id = frame
    goal.pose.position.x, goal.pose.position.y = float(x), float(y)
    q = goal.pose.orientation
    q.x, q.y, q.z, q.w = orientation
    return goal


def footstep_path(points, frame='world', orientation=(0.0, 0.0, 0.0, 1.0)) -> Path:
    """A footstep_plan message through ``points``."""
    path = Path()
    path.header.frame_id = frame
    for x, y in points:
        pose = PoseStamped()
        pose.header.frame_id = frame
        pose.pose.position.x, pose.pose.position.y = float(x), float(y)
        q = pose.pose.orientation
        q.x, q.y, q.z, q.w = orientation
        path.poses.append(pose)
    return path


BAD_GOALS = {
    'nan': (goal_pose(math.nan, 0.0), 'non-finite goal position'),
    'inf': (goal_pose(0.0, -math.inf), 'non-finite goal position'),
    '10_km_away': (goal_pose(1e4, 0.0), ('absurd', 'm away')),
    'wrong_frame': (goal_pose(1.0, 0.0, frame='odom'), "frame 'odom'"),
    'zero_quaternion': (goal_pose(1.0, 0.0, orientation=(0.0, 0.0, 0.0, 0.0)), 'norm'),
}
BAD_FOOTSTEPS = {
    'empty': (footstep_path([]), 'no poses'),
    'nan': (footstep_path([(0.2, -0.1), (math.nan, 0.1)]), 'non-finite'),
    '10_km_away': (footstep_path([(0.2, -0.1), (1e4, 0.1)]), ('absurd', 'm away')),
    'wrong_frame': (footstep_path([(0.2, -0.1)], frame='map'), "frame 'map'"),
    'garbage_quaternion': (footstep_path([(0.2, -0.1)], orientation=(2.0, 0.0, 0.0, 2.0)),
                           'norm'),
}


@pytest.mark.parametrize('kind, case', [('goal', c) for c in sorted(BAD_GOALS)]
                         + [('footsteps', c) for c in sorted(BAD_FOOTSTEPS)])
def test_bad_goal_or_footstep_list_is_refused_with_the_reason(fresh, kind, case) -> None:
    """A bad goal or footstep list is refused with its reason on /diagnostics.

    The node keeps standing on its plan, and a good goal afterwards is walked to.
    """
    message, reasons = (BAD_GOALS if kind == 'goal' else BAD_FOOTSTEPS)[case]
    reasons = (reasons,) if isinstance(reasons, str) else reasons
    since = len(fresh.statuses)
    (fresh.goal_pub if kind == 'goal' else fresh.footsteps_pub).publish(message)
    status = fresh.wait_status(
        lambda s: reports(s, *reasons) and 'refused' in s.message, since=since)
    assert status is not None, [text(s) for s in fresh.statuses[since:]]
    stamp = fresh.plan_from_state()
    assert len(fresh.refs['footsteps'].path(stamp).times_ns) == 0, 'not standing any more'
    fresh.goal_pub.publish(goal_pose(*(fresh.position + [0.6, 0.0])))
    walking = fresh.probe.spin_until(
        lambda: len(fresh.refs['footsteps'].path().times_ns) > 0, 5.0,
        every=fresh.publish_state, period=0.05)
    assert walking, fresh.planner.output()


CLIPPED = {
    'steps_beyond_the_limits': [(1.5, -0.1), (3.0, 0.1), (4.5, -0.1)],
    'steps_too_wide': [(0.2, -0.5), (0.4, 0.5), (0.6, -0.5)],
    'crossing_feet': [(0.2, -0.1), (0.4, -0.3), (0.6, -0.1)],
}


def published_footholds(session, points) -> np.ndarray:
    """Publish a footstep list (relative to the standing position).

    Return the footholds the planner then publishes.
    """
    session.footsteps_pub.publish(footstep_path(np.add(points, session.position)))
    found = session.probe.spin_until(
        lambda: len(session.refs['footsteps'].path().times_ns) >= len(points)
        and session.refs['footsteps'].path(), 5.0, every=session.publish_state, period=0.05)
    assert found, session.planner.output()
    return found.positions[:, :2]


@pytest.mark.parametrize('case', sorted(CLIPPED))
def test_footsteps_beyond_the_limits_or_crossing_are_clipped_to_the_limits(fresh, case) -> None:
    """Footholds too far apart, too wide or crossing are moved within the step limits.

    Every published increment is at most max_step_length long and between min_step_width and
    max_step_width wide, alternating sides (the feet never cross).
    """
    steps = published_footholds(fresh, CLIPPED[case])
    increments = np.diff(steps, axis=0)
    tol = 1e-6
    assert np.all(np.abs(increments[:, 0]) <= DEFAULTS.max_step_length + tol), increments
    widths = np.abs(increments[:, 1])
    assert np.all(widths >= DEFAULTS.min_step_width - tol), increments
    assert np.all(widths <= DEFAULTS.max_step_width + tol), increments
    assert np.all(np.sign(increments[1:, 1]) == -np.sign(increments[:-1, 1])), increments
    assert np.isfinite(steps).all()


@pytest.mark.parametrize('case', sorted(CLIPPED))
def test_clipped_footsteps_come_with_a_reason(fresh, case) -> None:
    """A footstep list the planner had to clip is reported (WARN) with the reason."""
    since = len(fresh.statuses)
    published_footholds(fresh, CLIPPED[case])
    status = fresh.wait_status(lambda s: reports(s, 'clip', 'limit'), timeout=2.0,
                               since=since)
    assert status is not None, [text(s) for s in fresh.statuses[since:]]


# ------------------------------------------------------------------------ parameters
BAD_PARAMETERS = {
    'negative_height': ('com_height', -0.8, 'com_height'),
    'zero_step_duration': ('step_duration', 0.0, 'step_duration'),
    'zero_min_step_duration': ('min_step_duration', 0.0, 'min_step_duration'),
    'zero_sample_period': ('sample_period', 0.0, 'sample_period'),
    'zero_state_timeout': ('state_timeout', 0.0, 'state_timeout'),
    'unknown_basis': ('zmp_basis', 'quintic', 'zmp_basis'),
    'min_width_above_max': ('min_step_width', 0.5, 'min_step_width'),
    'max_width_below_min': ('max_step_width', 0.05, 'max_step_width'),
    'wrong_type': ('com_height', 'high', 'type'),
}


def parameter_values(session, client, names) -> list:
    """Current values of ``names`` through the parameter services."""
    from rclpy.parameter import parameter_value_to_python

    values = session.probe.request(lambda: client.get_parameters(list(names))).values
    return [parameter_value_to_python(v) for v in values]


def test_bad_parameters_are_refused_with_the_reason_and_nothing_changes(fresh) -> None:
    """Through SetParameters: each bad value is refused with a reason naming it (or its range).

    Every parameter keeps its value, and the references still use the old ones.
    """
    from rclpy.parameter import Parameter

    client = fresh.parameters()
    names = sorted(vars(DEFAULTS))
    before = parameter_values(fresh, client, names)
    for case, (name, value, reason) in sorted(BAD_PARAMETERS.items()):
        result = fresh.probe.request(lambda: client.set_parameters([Parameter(name, value=value)]))
        answer = result.results[0]
        assert not answer.successful, case
        assert reason in answer.reason or 'range' in answer.reason, (case, answer.reason)
    assert parameter_values(fresh, client, names) == before
    stamp = fresh.plan_from_state()
    com = fresh.refs['com_reference'].path(stamp)
    assert np.allclose(com.positions[:, 2], DEFAULTS.com_height)
    assert np.allclose(np.diff(com.times_ns), DEFAULTS.sample_period * 1e9, atol=2)


@pytest.mark.parametrize('changes', [
    [('com_height', 1.0), ('min_step_width', 0.5)],          # one good, one inconsistent
    [('min_step_width', 0.3), ('max_step_width', 0.25)],     # each in range, together inverted
    [('sample_period', 0.02), ('zmp_basis', 'quintic')],
], ids=['good_and_bad', 'inverted_together', 'good_and_unknown_basis'])
def test_atomic_parameter_change_with_a_bad_value_is_not_half_applied(fresh, changes) -> None:
    """An atomic SetParameters with one bad value is refused as a whole with a reason.

    Neither parameter changes and the next references use the old values.
    """
    from rclpy.parameter import Parameter

    client = fresh.parameters()
    names = [name for name, _ in changes]
    before = parameter_values(fresh, client, names)
    result = fresh.probe.request(lambda: client.set_parameters_atomically(
        [Parameter(name, value=value) for name, value in changes]))
    assert not result.result.successful
    assert result.result.reason
    assert parameter_values(fresh, client, names) == before
    stamp = fresh.plan_from_state()
    com = fresh.refs['com_reference'].path(stamp)
    assert np.allclose(com.positions[:, 2], DEFAULTS.com_height)
    assert np.allclose(np.diff(com.times_ns), DEFAULTS.sample_period * 1e9, atol=2)


# ---------------------------------------------------------------------- capturability
def test_not_capturable_is_an_error_with_the_margin_then_recovers(fresh) -> None:
    """A push no step within the limits can absorb gives ERROR 'not capturable'.

    With a negative margin and the best (finite) plan; states that are capturable again bring the
    status back to OK.
    """
    since = len(fresh.statuses)
    stamp = fresh.publish_state(velocity=(6.0, 0.0))
    error = fresh.wait_status(lambda s: level_name(s) == 'ERROR', since=since)
    assert error is not None, [text(s) for s in fresh.statuses[since:]]
    assert 'not capturable' in error.message
    values = diagnostics_values(error)
    assert values['capturable'] == 'false'
    assert float(values['capturability_margin_m']) < 0.0
    assert fresh.probe.spin_until(lambda: fresh.answered(stamp), 5.0), 'no best plan'
    assert np.isfinite(fresh.refs['zmp_reference'].path(stamp).positions).all()
    since = len(fresh.statuses)
    ok = fresh.probe.spin_until(
        lambda: next((s for s in fresh.statuses[since:] if level_name(s) == 'OK'), None),
        10.0, every=fresh.publish_state, period=0.02)
    assert ok is not None, [text(s) for s in fresh.statuses[since:]][-5:]
    assert diagnostics_values(ok)['capturable'] == 'true'


# ---------------------------------------------------------------------------- faults
def test_state_publisher_killed_and_restarted(fresh) -> None:
    """A sim_node publishing com_state is SIGKILLed: the planner goes STALE and stays up.

    A new sim_node is planned from again and the status returns to OK.
    """
    sims = []
    try:
        for attempt in range(2):
            since = len(fresh.statuses)
            count = fresh.reference_count()
            x, y = fresh.position
            sim = sim_process(fresh.tmp_path, '-r', f'__ns:={NAMESPACE}', '-p', 'rate:=100.0',
                              '-p', f'initial_x:={float(x)!r}', '-p', f'initial_y:={float(y)!r}',
                              name=f'sim_{attempt}')
            sims.append(sim)
            planned = fresh.probe.spin_until(lambda: fresh.reference_count() > count + 20,
                                             30.0)
            assert planned, sim.output()
            ok = fresh.wait_status(lambda s: level_name(s) == 'OK', since=since)
            assert ok is not None, [text(s) for s in fresh.statuses[since:]]
            sim.process.send_signal(signal.SIGKILL)
            sim.process.wait(10.0)
            since = len(fresh.statuses)
            stale = fresh.wait_status(lambda s: level_name(s) == 'STALE', since=since)
            assert stale is not None, [text(s) for s in fresh.statuses[since:]]
            assert fresh.alive()
    finally:
        for sim in sims:
            sim.stop()
    fresh.plan_from_state()


def test_planner_killed_and_restarted_late_subscriber_gets_the_latest_plan(session) -> None:
    """The planner process is SIGKILLed and started again.

    It plans from the next states, and a subscriber created afterwards still receives that latest
    plan (transient-local) without any new state.
    """
    session.restart_planner()
    session.position = np.zeros(2)
    stamp = session.plan_from_state(position=(0.01, 0.0), timeout=30.0)
    late = {name: Latest(session.probe, Path, name, reference_qos()) for name in REFERENCES}
    # (States still in flight may be answered after the late subscription: it must end up
    # with the newest plan the session saw.)
    got = session.probe.spin_until(
        lambda: all(late[name].data is not None
                    and late[name].stamps[-1] == max(session.refs[name].stamps)
                    for name in REFERENCES), 5.0)
    assert got, 'the late subscriber did not get the latest plan'
    for name in REFERENCES:
        assert late[name].stamps[-1] == max(session.refs[name].stamps), name
    assert max(late['com_reference'].stamps) >= stamp
    assert late['com_reference'].path().positions[0, 0] == pytest.approx(0.01)
    session.plan_from_state()


def test_recorder_killed_the_planner_keeps_going(fresh) -> None:
    """A recorder of the planner's topics is SIGKILLed mid-run.

    The planner stays up and answers each of the next 30 states (sent one after the other,
    each once the one before was answered).
    """
    topics = [f'{NAMESPACE}/{name}' for name in REFERENCES + ('com_state',)]
    recorder = NodeProcess(module_command('ros.recorder', '-o', str(fresh.tmp_path / 'bag'),
                                          *topics), fresh.tmp_path / 'recorder.log')
    try:
        assert fresh.probe.spin_until(lambda: fresh.state_pub.get_subscription_count() > 1,
                                      30.0, every=fresh.publish_state, period=0.05), \
            recorder.output()
        fresh.probe.spin_until(lambda: False, 1.0, every=fresh.publish_state, period=0.02)
        recorder.process.send_signal(signal.SIGKILL)
        recorder.process.wait(10.0)
    finally:
        recorder.stop()
    for k in range(30):
        assert fresh.plan_from_state(timeout=10.0), f'state {k} after the kill not answered'
    assert fresh.alive()


def test_no_reference_was_ever_non_finite(fresh) -> None:
    """Of all the reference messages received during the module, none held a NaN or inf.

    Whatever ran before: at least this test's own plans were received and checked.
    """
    seen = fresh.references_seen
    fresh.plan_from_state(velocity=(0.2, -0.1))
    # (The check's own subscriptions are not those plan_from_state waits on: their messages
    # may still be on their way.)
    assert fresh.probe.spin_until(lambda: fresh.references_seen >= seen + len(REFERENCES),
                                  10.0), (seen, fresh.references_seen)
    assert not fresh.non_finite, fresh.non_finite[:10]


def test_throttled_warnings_log_once_per_period_and_key(monkeypatch) -> None:
    """A flood of bad input logs one warning per period per kind, again after a period.

    (rclpy's own throttle costs ~0.45 ms per call, logged or not.) The clock is the test's.
    """
    import time

    from bipedplan_ros.ros.spin import ThrottledWarnings

    now = [1000.0]
    monkeypatch.setattr(time, 'monotonic', lambda: now[0])

    class Collect:
        def __init__(self) -> None:
            self.lines = []

        def warning(self, text) -> None:
            self.lines.append(text)

    logger = Collect()
    warn = ThrottledWarnings(logger, period=0.2)
    for _ in range(1000):
        warn('a', 'bad state')
        warn('b', 'bad goal')
    assert logger.lines == ['bad state', 'bad goal']
    now[0] += 0.199
    warn('a', 'bad state, still within the period')
    assert logger.lines == ['bad state', 'bad goal']
    now[0] += 0.002
    warn('a', 'bad state again')
    assert logger.lines == ['bad state', 'bad goal', 'bad state again']
