# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``planner_node``: the ROS 2 shell around :class:`bipedplan_ros.Planner` (contract section 2).

Every callback is a short pipeline: message -> checks (:mod:`.checks`) -> planner -> plan
-> messages (:mod:`.paths`, :mod:`.markers`, :mod:`.diagnostics`). Bad input is never
raised out of a callback: it is ignored, counted and reported on ``/diagnostics``, and
the last valid plan stays published.

Run it with the package defaults::

    planner_node --ros-args --params-file config/planner.yaml

``--managed`` runs it as a lifecycle node (:mod:`.managed_planner`). ``--floor`` (a benchmark
aid, not for robots) answers every state by re-stamping and republishing the last plan
without calling the planner: the bare cost of building, serialising and publishing the same
messages. Goals, footstep lists, services and parameter changes still plan.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any, Callable

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from . import checks
from .diagnostics import PlannerStatus
from .node_parameters import (declare_hardware_id, declare_planner_parameters,
                              node_parameter_change, planner_params_change)
from .node_status import DIAGNOSTICS_CHECK_PERIOD, NodeStatus
from .odometry import read_odometry
from .paths import ReferenceArrays, sample_plan
from .plan_output import PlanOutput
from .qos import REFERENCE_QOS, STATE_QOS
from .spin import run_node, ThrottledWarnings
from .table_check import verify_tables
from .warm_up import warm_up
from ..core.constants import NS_PER_S
from ..core.footsteps import LEFT, RIGHT
from ..exceptions import InvalidInput
from ..online.planner import Planner, PREPARE_MARGIN

__all__ = ['PlannerNode', 'REFERENCE_QOS', 'STATE_QOS', 'main']

#: Markers are for eyes: published at most at 1 / MARKER_PERIOD [Hz].
MARKER_PERIOD = 0.2
#: A replan slower than this is logged with its input [s].
SLOW_SOLVE = 0.05


class PlannerNode(NodeStatus, Node):
    """Plans CoM/ZMP references from ``com_state`` toward a goal or along given footholds."""

    def __init__(self, *, floor: bool = False, **kwargs: Any) -> None:
        super().__init__('planner_node', **kwargs)
        self._configure(floor)
        self._activate()

    def _configure(self, floor: bool) -> None:
        """Declare and check the parameters, make the planner and the interfaces.

        Nothing is published yet (a managed node's configure, :mod:`.managed_planner`).
        """
        verify_tables()                  # a changed message layout stops the node here
        self._floor = floor
        self._active = False
        self._planner = Planner(declare_planner_parameters(self))
        self._hardware_id = declare_hardware_id(self)
        self._warn = ThrottledWarnings(self.get_logger())
        try:                             # (the first state and goal then cost what others do)
            warm_up(self._planner.params)
            self._planner.unit()         # (its unit transition made now, not at the first state)
        except Exception as error:  # noqa: BLE001 - a slow first state, not a stopped node
            self.get_logger().warning(f'warm-up failed (the first states will be slower): '
                                      f'{type(error).__name__}: {error}')
        self._status = PlannerStatus()
        self._logged_errors: set[str] = set()

        self._state: checks.StateSample | None = None
        self._plan: Any = None
        self._refs: ReferenceArrays | None = None
        self._plan_stamp_ns = 0
        self._sent_ns = 0                # [ns, perf_counter] when the last references went out
        self._last_plan_t = math.inf     # [s] state time of the last plan (-> its interval)
        self._markers_due = False        # periodic work waiting for the next state's callback
        self._diagnostics_due = False
        self._time_switched = False      # use_sim_time is being switched (a set in progress)
        self._create_interfaces()

    def _activate(self) -> None:
        """Start planning and publishing: the timers, then the first status."""
        self._active = True
        self._timers = [self.create_timer(DIAGNOSTICS_CHECK_PERIOD, self._on_diagnostics_timer),
                        self.create_timer(MARKER_PERIOD, self._on_markers_timer)]
        self._publish_diagnostics()
        self.get_logger().info(f'planning in {self._output.frame_id!r}'
                               f'{" (floor mode: no planning)" if self._floor else ""}')

    def _create_interfaces(self) -> None:
        """The topics, services and parameter callbacks of contract section 2."""
        self._output = PlanOutput(self, self._planner.params.world_frame)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        # (Raw: the bytes are read by read_odometry, ~30 us a state less than rclpy's.)
        self.create_subscription(Odometry, 'com_state', self._on_state, STATE_QOS, raw=True)
        self.create_subscription(PoseStamped, 'goal_pose', self._on_goal, 10)
        self.create_subscription(Path, 'footstep_plan', self._on_footsteps, 10)
        self.create_service(Trigger, 'replan', self._on_replan)
        self.create_service(Trigger, 'reset', self._on_reset)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)

    # ---------------------------------------------------------------- callbacks

    def _on_state(self, data: bytes | Odometry) -> None:
        """Check the state, replan from it (push recovery) and publish the references.

        ``data``: the serialized ``nav_msgs/Odometry`` (or the message). A state answered counts
        its delay and the node's response time on /diagnostics.
        """
        if not self._active:
            return
        taken_ns = time.perf_counter_ns()
        self._status.counts['states_received'] += 1
        params = self._planner.params
        msg = _odometry(data)
        problem = checks.odometry_problem(msg, params.world_frame) if msg is not None else \
            'com_state: not a nav_msgs/Odometry (its bytes do not deserialize)'
        if problem is None:
            state = checks.state_from_odometry(msg)
            now_ns = self._now_ns()
            problem = checks.stamp_problem(
                state.stamp_ns, self._state.stamp_ns if self._state else None, now_ns,
                params.state_timeout)
        if problem:
            self._status.counts['states_rejected'] += 1
            self._reject(problem)
            return
        self._state = state
        sent_before = self._sent_ns
        if state.stamp_ns == self._plan_stamp_ns and self._refs is not None:
            # The same state again (a lockstep robot resends one that may have been lost):
            # the same plan again, so that what follows does not depend on the repeat.
            self._publish_references(state.stamp_ns)
        elif self._floor and self._refs is not None:
            self._publish_references(state.stamp_ns)
        elif params.replan_on_state or self._refs is None:
            self._plan_and_publish()
        if self._sent_ns != sent_before:         # (answered: its references went out)
            self._status.record_state((now_ns - state.stamp_ns) / NS_PER_S,
                                      (self._sent_ns - taken_ns) / NS_PER_S)
        # The periodic work due (markers, the once-a-second status) now, just after the
        # references went out: the next state is a whole interval away.
        if self._markers_due:
            self._publish_markers()
        if self._diagnostics_due:
            self._publish_diagnostics()
        self._check_diagnostics()

    def _on_goal(self, msg: PoseStamped) -> None:
        """Walk to the goal pose; the planner generates the footsteps."""
        self._take(msg, 'goal refused', checks.goal_problem, checks.goal_from_pose,
                   self._planner.set_goal)

    def _on_footsteps(self, msg: Path) -> None:
        """Step on the given footholds (the first is the next step); replaces any goal."""
        self._take(msg, 'footstep_plan refused', checks.footholds_problem,
                   checks.footholds_from_path, self._planner.set_footsteps)

    def _take(self, msg: Any, what: str, problem_of: Callable[[Any, str], str | None],
              convert: Callable[[Any], tuple], request: Callable[..., Any]) -> None:
        """Check a request message, hand its numbers to the planner and replan.

        Or record why not (after ``what``) instead of raising; report clipped footholds.
        """
        problem = problem_of(msg, self._planner.params.world_frame)
        if problem:
            self._reject(f'{what}: {problem}')
            return
        args = convert(msg)
        try:
            notices = request(*args)
        except InvalidInput as error:
            self._reject(f'{what}: {error}')
            return
        except Exception as error:  # noqa: BLE001 - a planner bug must not stop the node
            self._fail(what, error)
            return
        if notices:
            more = f' (+{len(notices) - 1} more)' if len(notices) > 1 else ''
            self._reject(f'footstep_plan clipped to the step limits: {notices[0]}{more}')
        self._replan_latest()

    def _on_replan(self, request: Trigger.Request, response: Trigger.Response) -> Any:
        """Replan now from the latest state; the message gives step lengths or why not."""
        response.success, response.message = self._replan_latest()
        return response

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Any:
        """Drop goal and plan, stand still on the current footholds."""
        self._planner.reset()
        ok, message = self._replan_latest()
        response.success = True
        response.message = f'reset; {message}' if ok else 'reset'
        return response

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """Validate a parameter change as a whole; refuse it with the reason, or apply it.

        ``use_sim_time`` is rclpy's (its time source switches the clock); a switch is
        noted here and starts over after the change (:meth:`_after_set_parameters`).
        """
        changes, switched = node_parameter_change(parameters,
                                                  self.get_parameter('use_sim_time').value)
        result = planner_params_change(changes, self._planner.params, self._planner.set_params)
        if result.successful:
            self._output.set_frame(self._planner.params.world_frame)
        self._time_switched = switched and result.successful
        return result

    def _after_set_parameters(self, parameters: list[Parameter]) -> None:
        """A parameter change went through: replan with the new parameters.

        After a ``use_sim_time`` switch the state, plan and goal are in the other time base: they
        are dropped and the next state starts afresh, standing on the same feet.
        """
        if self._time_switched:
            self._time_switched = False
            feet = self._planner.feet and (self._planner.feet[LEFT], self._planner.feet[RIGHT])
            self._planner = Planner(self._planner.params, *(feet or ()))
            self._state, self._plan, self._refs = None, None, None
            self._last_plan_t = math.inf
            self.get_logger().warning(
                f'use_sim_time is now {self.get_parameter("use_sim_time").value}: state, '
                'plan and goal dropped; planning again from the next com_state')
        self._replan_latest()

    def _on_markers_timer(self) -> None:
        """Markers at most 1 / MARKER_PERIOD per second.

        After the next state's references (building them would delay a state arriving meanwhile),
        or at the next tick if no state came.
        """
        if self._markers_due:
            self._publish_markers()
        else:
            self._markers_due = True

    # ---------------------------------------------------------------- pipeline

    def _replan_latest(self) -> tuple[bool, str]:
        """Replan from the latest accepted state; return (capturable, message or reason)."""
        if not self._active:
            return False, 'inactive (a managed node not activated)'
        if self._state is None:
            return False, 'no com_state received yet'
        age = (self._now_ns() - self._state.stamp_ns) / NS_PER_S
        if age > self._planner.params.state_timeout:
            return False, f'stale state: the latest com_state is {age:.3f} s old'
        plan = self._plan_and_publish()
        if plan is None:
            return False, self._status.last_error
        self._check_diagnostics()
        return bool(plan.capturable), str(plan.message)

    def _plan_and_publish(self) -> Any:
        """Plan from ``self._state`` and publish; None (with the reason recorded) if not."""
        state = self._state
        try:
            plan = self._planner.replan(state.t, state.position, state.velocity)
            refs = sample_plan(plan, self._planner.params.sample_period)
        except InvalidInput as error:
            self._reject(f'replan failed: {error}')
            return None
        except Exception as error:  # noqa: BLE001 - a planner bug must not stop the node
            self._fail('replan', error)
            return None
        finite = refs.sampled_finite         # (found while sampling, or checked now)
        if not (refs.is_finite() if finite is None else finite):
            self._reject('planner returned a non-finite plan; keeping the last one', 'ERROR')
            return None
        self._plan, self._refs = plan, refs
        if plan.solve_time > SLOW_SOLVE:
            self._warn('slow replan',
                       f'slow replan: {plan.solve_time * 1e3:.0f} ms from t={state.t!r}, '
                       f'position={state.position.tolist()}, '
                       f'velocity={state.velocity.tolist()} ({plan.message})')
        self._status.record_solve(plan.solve_time)
        self._publish_references(state.stamp_ns)
        self._prepare(state.t)
        return plan

    def _prepare(self, t: float) -> None:
        """Use the idle time until the next state.

        If it comes after a touchdown, have that replan's new horizon ready (building it then would
        delay the replan).
        """
        interval = t - self._last_plan_t
        self._last_plan_t = t
        try:
            self._planner.prepare(min(max(PREPARE_MARGIN * interval, 1e-3), 0.05))
        except Exception as error:  # noqa: BLE001 - a planner bug must not stop the node
            self._fail('prepare', error)

    def _publish_references(self, stamp_ns: int) -> None:
        """Stamp the references with the state's stamp and publish them."""
        self._output.publish_references(stamp_ns, self._refs, self._planner.params.com_height)
        self._sent_ns = time.perf_counter_ns()
        self._plan_stamp_ns = stamp_ns
        self._status.counts['plans_published'] += 1

    def _publish_markers(self) -> None:
        """Publish the markers of the latest plan (unless already published)."""
        self._markers_due = False
        if self._plan is None:
            return
        try:
            markers = self._output.build_markers(self._plan, self._refs, self._plan_stamp_ns,
                                                 self._planner.params.com_height)
        except Exception as error:  # noqa: BLE001 - markers must never stop the node
            self._fail('markers', error)
            return
        if markers is not None:
            self._output.publish_markers(markers)


def _odometry(data: Any) -> Any:
    """The fields of a com_state's bytes (:func:`~.odometry.read_odometry`).

    rclpy reads what that does not; None for bytes that are not an Odometry.
    """
    if not isinstance(data, (bytes, bytearray)):
        return data                              # (a message)
    try:
        return read_odometry(data)
    except ValueError:
        pass
    from rclpy.serialization import deserialize_message
    try:
        return deserialize_message(data, Odometry)
    except Exception:  # noqa: BLE001 - rclpy raises its own types for garbage
        return None


def _parse_args(argv: list[str]) -> argparse.Namespace:
    """The node's own options (the ROS arguments removed)."""
    parser = argparse.ArgumentParser(prog='planner_node', description=__doc__.split('\n')[0])
    parser.add_argument('--floor', action='store_true',
                        help='benchmark floor: republish the last plan, do not plan')
    parser.add_argument('--managed', action='store_true', help='a lifecycle node')
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Run ``planner_node [--floor] [--managed] [--ros-args ...]`` until SIGINT/SIGTERM.

    Return the exit status.
    """
    from rclpy.utilities import remove_ros_args

    args = sys.argv[1:] if argv is None else list(argv)
    options = _parse_args(remove_ros_args(['planner_node', *args])[1:])
    from .managed_planner import ManagedPlannerNode

    node_class = ManagedPlannerNode if options.managed else PlannerNode
    return run_node('planner_node', lambda: node_class(floor=options.floor), args)


if __name__ == '__main__':
    sys.exit(main())
