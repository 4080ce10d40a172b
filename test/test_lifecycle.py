# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``planner_node --managed``: the lifecycle transitions through the standard services.

The planner's ``/diagnostics`` is remapped into the test's namespace, so that only its own
statuses are counted.
"""

from __future__ import annotations

from collections.abc import Iterator

from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from node_helpers import (CONFIG, module_command, NodeProcess, PlannerSession, reference_qos,
                          REFERENCES)
import pytest
from visualization_msgs.msg import Marker, MarkerArray

NAMESPACE = '/lifecycle'
#: How long the probe watches for anything published where nothing may be [s].
QUIET = 0.5
#: [s] A transition unanswered this long has lost its answer (Managed.transition).
LOST = 5.0
#: The primary state each transition leads to when it succeeds.
GOAL = {Transition.TRANSITION_CONFIGURE: State.PRIMARY_STATE_INACTIVE,
        Transition.TRANSITION_CLEANUP: State.PRIMARY_STATE_UNCONFIGURED,
        Transition.TRANSITION_ACTIVATE: State.PRIMARY_STATE_ACTIVE,
        Transition.TRANSITION_DEACTIVATE: State.PRIMARY_STATE_INACTIVE,
        Transition.TRANSITION_UNCONFIGURED_SHUTDOWN: State.PRIMARY_STATE_FINALIZED,
        Transition.TRANSITION_INACTIVE_SHUTDOWN: State.PRIMARY_STATE_FINALIZED,
        Transition.TRANSITION_ACTIVE_SHUTDOWN: State.PRIMARY_STATE_FINALIZED}


class Managed:
    """A managed planner process, the probe's session with it and the lifecycle clients."""

    def __init__(self, tmp_path, *ros_args: str) -> None:
        command = module_command('ros.planner_node', '--managed', '--ros-args',
                                 '--params-file', str(CONFIG), '-r', f'__ns:={NAMESPACE}',
                                 '-r', '/diagnostics:=diagnostics', *ros_args)
        self.session = PlannerSession(NodeProcess(command, tmp_path / 'managed.log'),
                                      NAMESPACE, 'planner_node', 'lifecycle_probe')
        node = self.session.probe.node
        self.markers: list = []
        self.statuses: list = []
        node.create_subscription(MarkerArray, 'plan_markers', self.markers.append,
                                 reference_qos())
        node.create_subscription(DiagnosticArray, 'diagnostics',
                                 lambda msg: self.statuses.extend(msg.status), 50)
        self._change = node.create_client(ChangeState, 'planner_node/change_state')
        self._get = node.create_client(GetState, 'planner_node/get_state')

    def state(self) -> int:
        """The node's primary state id (lifecycle_msgs/State)."""
        probe = self.session.probe
        assert probe.spin_until(self._get.service_is_ready, 30.0), self.session.planner.output()
        return probe.request(lambda: self._get.call_async(GetState.Request())).current_state.id

    def transition(self, transition: int) -> bool:
        """Ask for ``transition`` (lifecycle_msgs/Transition id); whether it succeeded.

        A client that has just matched a service can lose its first answer (Fast DDS drops
        a response whose reader has not matched yet: ``Probe.request``). Unanswered after
        LOST seconds, the node's state tells: at the transition's goal, it succeeded; where
        it started, the request is sent once more (a transition that failed, as a configure
        with bad parameters, fails again; one never received is made now). Not blindly
        repeated: a second request of a transition that succeeded would be refused.
        """
        probe = self.session.probe
        assert probe.spin_until(self._change.service_is_ready, 30.0)
        before = self.state()
        request = ChangeState.Request()
        request.transition.id = transition
        future = self._change.call_async(request)
        if not probe.spin_until(future.done, LOST):
            now = self.state()
            if now == GOAL[transition]:
                return True
            assert now == before, (now, self.session.planner.output())
            future = self._change.call_async(request)
        assert probe.spin_until(future.done, 30.0), self.session.planner.output()
        return future.result().success

    def published(self) -> int:
        """References, markers and statuses received so far."""
        refs = sum(self.session.refs[name].count for name in REFERENCES)
        return refs + len(self.markers) + len(self.statuses)

    def assert_quiet(self) -> None:
        """States go in; nothing comes out (the node answers its services meanwhile)."""
        before = self.published()
        session = self.session
        session.probe.spin_until(lambda: False, QUIET, every=session.publish_state, period=0.02)
        assert 'inactive' in session.probe.trigger('replan').message
        session.probe.spin_for(QUIET)
        assert self.published() == before, session.planner.output()


@pytest.fixture
def managed(tmp_path) -> Iterator[Managed]:
    """A managed planner (unconfigured at start) and the probe's session with it."""
    node = Managed(tmp_path)
    yield node
    assert node.session.close() == 0, node.session.planner.output()


def test_managed_planner_goes_through_the_lifecycle_publishing_only_while_active(
        managed) -> None:
    """Unconfigured and inactive the node publishes nothing.

    Active it plans from states with its status on /diagnostics; deactivated it clears the markers
    (DELETEALL) and is quiet again; it activates again, cleans up, configures again and shuts down.
    """
    assert managed.state() == State.PRIMARY_STATE_UNCONFIGURED
    managed.session.probe.spin_for(QUIET)
    assert managed.published() == 0 and managed.session.state_pub.get_subscription_count() == 0

    assert managed.transition(Transition.TRANSITION_CONFIGURE)
    assert managed.state() == State.PRIMARY_STATE_INACTIVE
    managed.session.wait_connected()
    managed.assert_quiet()

    assert managed.transition(Transition.TRANSITION_ACTIVATE)
    assert managed.state() == State.PRIMARY_STATE_ACTIVE
    managed.session.plan_from_state()
    probe = managed.session.probe
    assert probe.spin_until(lambda: managed.markers and managed.statuses, 5.0)
    assert managed.statuses[-1].name.endswith('planner_node: planner')

    assert managed.transition(Transition.TRANSITION_DEACTIVATE)
    assert managed.state() == State.PRIMARY_STATE_INACTIVE
    assert probe.spin_until(lambda: managed.markers[-1].markers[0].action == Marker.DELETEALL,
                            5.0)
    managed.assert_quiet()

    assert managed.transition(Transition.TRANSITION_ACTIVATE)
    managed.session.plan_from_state()
    assert managed.transition(Transition.TRANSITION_DEACTIVATE)
    assert managed.transition(Transition.TRANSITION_CLEANUP)
    assert managed.state() == State.PRIMARY_STATE_UNCONFIGURED
    assert probe.spin_until(lambda: managed.session.state_pub.get_subscription_count() == 0,
                            10.0)
    assert managed.transition(Transition.TRANSITION_CONFIGURE)
    managed.session.wait_connected()
    assert managed.transition(Transition.TRANSITION_INACTIVE_SHUTDOWN)
    assert managed.state() == State.PRIMARY_STATE_FINALIZED


def test_managed_planner_with_bad_parameters_fails_configure_and_stays_unconfigured(
        tmp_path) -> None:
    """Parameters the planner refuses fail the configure transition.

    The node lives on, unconfigured, and says why.
    """
    node = Managed(tmp_path, '-p', 'min_step_width:=0.9')
    try:
        assert not node.transition(Transition.TRANSITION_CONFIGURE)
        assert node.state() == State.PRIMARY_STATE_UNCONFIGURED
        assert node.published() == 0
    finally:
        code = node.session.close()
    assert code == 0
    assert 'configure failed' in node.session.planner.output()
    assert 'min_step_width' in node.session.planner.output()
