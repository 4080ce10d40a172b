# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``planner_node``: the ROS 2 shell around :class:`bipedplan_ros.Planner` (contract section 2).

Every callback is a short pipeline: message -> numpy (:mod:`.conversions`) -> planner ->
messages. Bad input is never raised out of a callback: it is ignored, counted and reported
on ``/diagnostics``, and the last valid plan stays published.

Run it with the package defaults::

    planner_node --ros-args --params-file config/planner.yaml

``--floor`` (a benchmark aid, not for robots) answers every state by re-stamping and
republishing the last plan without calling the planner: the bare cost of building,
serialising and publishing the same messages. Goals, footstep lists, the services and
parameter changes still plan (so the floor republishes a walking plan of realistic size).
"""

from __future__ import annotations

import argparse
import math
import sys
import traceback
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from . import conversions
from ..exceptions import InvalidInput
from ..online.params import PARAMETER_INFO, PlannerParams, ZMP_BASES, from_mapping
from ..online.planner import Planner
from .spin import ThrottledWarnings, run_node

#: References: a late subscriber (RViz, the recorder) gets the latest plan.
REFERENCE_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Measured state: only the newest matters.
STATE_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                       reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
#: Rate of the diagnostics check; a status is published on change and at least every
#: ``DIAGNOSTICS_PERIOD`` [s].
DIAGNOSTICS_CHECK_PERIOD = 0.1
DIAGNOSTICS_PERIOD = 1.0
#: A status change is published at once unless the last status is younger than this [s].
DIAGNOSTICS_MIN_INTERVAL = 0.05
#: Markers are for eyes: published at most at 1 / MARKER_PERIOD [Hz].
MARKER_PERIOD = 0.2
#: A rejected input keeps the status at WARN for this long [s].
WARN_HOLD = 1.0
#: A replan slower than this is logged with its input [s].
SLOW_SOLVE = 0.05
#: A touchdown is prepared for when it comes within this many state intervals.
PREPARE_MARGIN = 1.5
#: Solve times kept for the percentiles on /diagnostics.
SOLVE_WINDOW = 10000
#: The percentiles are recomputed at most this often [s] (over 10000 solves, ~0.3 ms: at
#: 500 Hz, once a second delayed the state behind it), and whenever the solves doubled.
PERCENTILE_PERIOD = 5.0


def parameter_descriptor(name: str) -> ParameterDescriptor:
    """The descriptor (description and range) ``name`` is declared with."""
    info = PARAMETER_INFO[name]
    descriptor = ParameterDescriptor(name=name, description=info['description'])
    if name == 'zmp_basis':
        descriptor.additional_constraints = f'one of {", ".join(ZMP_BASES)}'
    elif name == 'world_frame':
        descriptor.additional_constraints = 'not empty'
    lo, hi = info.get('range', (None, None))
    if isinstance(lo, int) and isinstance(hi, int):
        descriptor.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
    elif lo is not None:
        descriptor.floating_point_range = [
            FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    return descriptor


class PlannerNode(Node):
    """Plans CoM/ZMP references from ``com_state`` toward a goal or along given footholds."""

    def __init__(self, *, floor: bool = False, **kwargs: Any) -> None:
        super().__init__('planner_node', **kwargs)
        self._floor = floor
        defaults = PlannerParams()
        for name in PARAMETER_INFO:
            self.declare_parameter(name, getattr(defaults, name), parameter_descriptor(name))
        params = from_mapping({name: self.get_parameter(name).value for name in PARAMETER_INFO})
        self._planner = Planner(params)
        self._frame = params.world_frame
        self._messages = conversions.ReferenceMessages(self._frame)
        self._warn = ThrottledWarnings(self.get_logger())
        self._markers = conversions.MarkerBuilder(self._frame)

        self._state: conversions.StateSample | None = None
        self._plan: Any = None
        self._refs: conversions.ReferenceArrays | None = None
        self._plan_stamp_ns = 0
        self._last_plan_t = math.inf     # [s] state time of the last plan (-> its interval)
        self._markers_stamp_ns = -1
        self._markers_due = False        # periodic work waiting for the next state's callback
        self._diagnostics_due = False
        self._counts = {'states_received': 0, 'states_rejected': 0, 'plans_published': 0}
        self._solve_times = np.zeros(SOLVE_WINDOW)
        self._solves = 0
        self._percentiles = (0, 0, 0.0, 0.0)   # (when [ns], of how many solves, p50, p99)
        self._last_error = ''
        self._last_error_level = 'WARN'
        self._last_error_ns: int | None = None
        self._status: tuple[str, str] | None = None
        self._status_ns = 0
        self._logged_errors: set[str] = set()

        self._zmp_pub = self.create_publisher(Path, 'zmp_reference', REFERENCE_QOS)
        self._com_pub = self.create_publisher(Path, 'com_reference', REFERENCE_QOS)
        self._dcm_pub = self.create_publisher(Path, 'dcm_reference', REFERENCE_QOS)
        self._footsteps_pub = self.create_publisher(Path, 'footsteps', REFERENCE_QOS)
        self._markers_pub = self.create_publisher(MarkerArray, 'plan_markers', REFERENCE_QOS)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(Odometry, 'com_state', self._on_state, STATE_QOS)
        self.create_subscription(PoseStamped, 'goal_pose', self._on_goal, 10)
        self.create_subscription(Path, 'footstep_plan', self._on_footsteps, 10)
        self.create_service(Trigger, 'replan', self._on_replan)
        self.create_service(Trigger, 'reset', self._on_reset)
        self.create_timer(DIAGNOSTICS_CHECK_PERIOD, self._on_diagnostics_timer)
        self.create_timer(MARKER_PERIOD, self._on_markers_timer)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self._publish_diagnostics()
        self.get_logger().info(
            f'planning in {self._frame!r}{" (floor mode: no planning)" if floor else ""}')

    # ---------------------------------------------------------------- callbacks

    def _on_state(self, msg: Odometry) -> None:
        """Check the state, replan from it (push recovery) and publish the references."""
        self._counts['states_received'] += 1
        params = self._planner.params
        problem = conversions.odometry_problem(msg, params.world_frame)
        if problem is None:
            state = conversions.state_from_odometry(msg)
            problem = conversions.stamp_problem(
                state.stamp_ns, self._state.stamp_ns if self._state else None, self._now_ns(),
                params.state_timeout)
        if problem:
            self._counts['states_rejected'] += 1
            self._reject(problem)
            return
        self._state = state
        if self._floor and self._refs is not None:
            self._publish_references(state.stamp_ns)
        elif params.replan_on_state or self._refs is None:
            self._plan_and_publish()
        # The periodic work due (markers, the once-a-second status) now, just after the
        # references went out: the next state is a whole interval away.
        if self._markers_due:
            self._publish_markers()
        if self._diagnostics_due:
            self._publish_diagnostics()
        self._check_diagnostics()

    def _on_goal(self, msg: PoseStamped) -> None:
        """Walk to the goal pose; the planner generates the footsteps."""
        problem = conversions.goal_problem(msg, self._planner.params.world_frame)
        if problem:
            self._reject(f'goal refused: {problem}')
            return
        if self._call(self._planner.set_goal, *conversions.goal_from_pose(msg),
                      what='goal refused'):
            self._replan_latest()

    def _on_footsteps(self, msg: Path) -> None:
        """Step on the given footholds (the first is the next step); replaces any goal."""
        problem = conversions.footholds_problem(msg, self._planner.params.world_frame)
        if problem:
            self._reject(f'footstep_plan refused: {problem}')
            return
        if self._call(self._planner.set_footsteps, *conversions.footholds_from_path(msg),
                      what='footstep_plan refused'):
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
        """Validate a parameter change as a whole; refuse it with the reason, or apply it."""
        changes = {}
        for parameter in parameters:
            if parameter.type_ == Parameter.Type.NOT_SET:
                return SetParametersResult(successful=False,
                                           reason=f'{parameter.name} cannot be undeclared')
            changes[parameter.name] = parameter.value
        try:
            params = from_mapping(changes, base=self._planner.params)
            self._planner.set_params(params)
        except InvalidInput as error:
            return SetParametersResult(successful=False, reason=str(error))
        if params.world_frame != self._frame:
            self._frame = params.world_frame
            self._messages = conversions.ReferenceMessages(self._frame)
            self._markers = conversions.MarkerBuilder(self._frame)
        return SetParametersResult(successful=True)

    def _on_parameters_set(self, parameters: list[Parameter]) -> None:
        """Replan with the new parameters."""
        self._replan_latest()

    def _on_diagnostics_timer(self) -> None:
        """Publish the status when it changed (e.g. went stale) at once; once a second
        after the next state's references (or at the next tick if no state came)."""
        if self._now_ns() - self._status_ns >= DIAGNOSTICS_PERIOD * 1e9:
            if self._diagnostics_due:
                self._publish_diagnostics()
            else:
                self._diagnostics_due = True
        else:
            self._check_diagnostics(min_interval=0.0)

    def _on_markers_timer(self) -> None:
        """Markers at most 1 / MARKER_PERIOD per second: after the next state's references
        (their 0.4 ms would delay a state arriving meanwhile), or at the next tick if no
        state came."""
        if self._markers_due:
            self._publish_markers()
        else:
            self._markers_due = True

    def _publish_markers(self) -> None:
        """Publish the markers of the latest plan (unless already published)."""
        self._markers_due = False
        if self._plan is None or self._plan_stamp_ns == self._markers_stamp_ns:
            return
        self._markers_stamp_ns = self._plan_stamp_ns
        stamp = self._state_stamp_msg(self._plan_stamp_ns)
        try:
            markers = self._markers.build(self._plan, self._refs, stamp,
                                          self._planner.params.com_height)
        except Exception as error:  # noqa: BLE001 - markers must never stop the node
            self._fail('markers', error)
            return
        self._markers_pub.publish(markers)

    # ---------------------------------------------------------------- pipeline

    def _replan_latest(self) -> tuple[bool, str]:
        """Replan from the latest accepted state; return (capturable, message or reason)."""
        if self._state is None:
            return False, 'no com_state received yet'
        age = (self._now_ns() - self._state.stamp_ns) / 1e9
        if age > self._planner.params.state_timeout:
            return False, f'stale state: the latest com_state is {age:.3f} s old'
        plan = self._plan_and_publish()
        if plan is None:
            return False, self._last_error
        self._check_diagnostics()
        return bool(plan.capturable), str(plan.message)

    def _plan_and_publish(self) -> Any:
        """Plan from ``self._state`` and publish; None (with the reason recorded) if not."""
        state = self._state
        try:
            plan = self._planner.replan(state.t, state.position, state.velocity)
            refs = conversions.sample_plan(plan, self._planner.params.sample_period)
        except InvalidInput as error:
            self._reject(f'replan failed: {error}')
            return None
        except Exception as error:  # noqa: BLE001 - a planner bug must not stop the node
            self._fail('replan', error)
            return None
        if not refs.is_finite():
            self._reject('planner returned a non-finite plan; keeping the last one', 'ERROR')
            return None
        self._plan, self._refs = plan, refs
        if plan.solve_time > SLOW_SOLVE:
            self._warn('slow replan',
                       f'slow replan: {plan.solve_time * 1e3:.0f} ms from t={state.t!r}, '
                       f'position={state.position.tolist()}, '
                       f'velocity={state.velocity.tolist()} ({plan.message})')
        self._solve_times[self._solves % SOLVE_WINDOW] = plan.solve_time
        self._solves += 1
        self._publish_references(state.stamp_ns)
        # Idle time until the next state: if it comes after a touchdown, have that replan's
        # new horizon ready (it would cost it ~0.2 ms).
        interval = state.t - self._last_plan_t
        self._last_plan_t = state.t
        try:
            self._planner.prepare(min(max(PREPARE_MARGIN * interval, 1e-3), 0.05))
        except Exception as error:  # noqa: BLE001 - a planner bug must not stop the node
            self._fail('prepare', error)
        return plan

    def _publish_references(self, stamp_ns: int) -> None:
        """Stamp the references with the state's stamp and publish them."""
        messages = self._messages
        messages.write(stamp_ns, self._refs, self._planner.params.com_height)
        self._zmp_pub.publish(messages.zmp.data())
        self._com_pub.publish(messages.com.data())
        self._dcm_pub.publish(messages.dcm.data())
        self._footsteps_pub.publish(messages.footsteps.data())
        self._plan_stamp_ns = stamp_ns
        self._counts['plans_published'] += 1

    def _call(self, function: Any, *args: Any, what: str) -> bool:
        """Call a planner input method; record a refusal instead of raising."""
        try:
            notices = function(*args)
        except InvalidInput as error:
            self._reject(f'{what}: {error}')
            return False
        except Exception as error:  # noqa: BLE001 - a planner bug must not stop the node
            self._fail(what, error)
            return False
        if notices:
            more = f' (+{len(notices) - 1} more)' if len(notices) > 1 else ''
            self._reject(f'footstep_plan clipped to the step limits: {notices[0]}{more}')
        return True

    # ---------------------------------------------------------------- status

    def _reject(self, reason: str, level: str = 'WARN') -> None:
        """Record why an input was ignored and report it."""
        self._last_error = reason
        self._last_error_level = level
        self._last_error_ns = self._now_ns()
        self._warn('reject', reason)
        self._check_diagnostics()

    def _fail(self, what: str, error: Exception) -> None:
        """Record an unexpected exception (a bug) without stopping the node."""
        text = f'{what}: internal error {type(error).__name__}: {error}'
        if text not in self._logged_errors and len(self._logged_errors) < 100:
            self._logged_errors.add(text)
            self.get_logger().error(f'{text}\n{traceback.format_exc()}')
        self._reject(text, 'ERROR')

    def _level(self, now_ns: int) -> tuple[str, str]:
        """(level, message) of the planner now."""
        params = self._planner.params
        stale = (self._state is None
                 or (now_ns - self._state.stamp_ns) / 1e9 > params.state_timeout)
        recent = (self._last_error_ns is not None
                  and (now_ns - self._last_error_ns) / 1e9 <= WARN_HOLD)
        if self._plan is not None and not stale and not self._plan.capturable:
            return 'ERROR', 'not capturable'
        if recent:
            return self._last_error_level, self._last_error
        if stale:
            return 'STALE', 'stale state'
        return 'OK', 'ok'

    def _check_diagnostics(self, min_interval: float = DIAGNOSTICS_MIN_INTERVAL) -> None:
        """Publish the status at once if it changed (rate-limited by ``min_interval``)."""
        now_ns = self._now_ns()
        if self._level(now_ns) != self._status and \
                now_ns - self._status_ns >= min_interval * 1e9:
            self._publish_diagnostics(now_ns)

    def _publish_diagnostics(self, now_ns: int | None = None) -> None:
        """Publish the planner's status on /diagnostics."""
        now_ns = self._now_ns() if now_ns is None else now_ns
        level, message = self._level(now_ns)
        plan = self._plan
        p50, p99, worst = self._solve_percentiles(now_ns)
        values = {
            'solve_time_ms': f'{plan.solve_time * 1e3:.3f}' if plan is not None else '',
            'capturability_margin_m': f'{plan.margin:.4f}' if plan is not None else '',
            'capturable': str(bool(plan.capturable)).lower() if plan is not None else '',
            'state_age_s': (f'{(now_ns - self._state.stamp_ns) / 1e9:.3f}'
                            if self._state is not None else ''),
            'last_error': self._last_error,
            **{key: str(value) for key, value in self._counts.items()},
            'solve_time_p50_ms': f'{p50:.3f}',
            'solve_time_p99_ms': f'{p99:.3f}',
            'solve_time_max_ms': f'{worst:.3f}',
            'plan': str(plan.message) if plan is not None else '',
        }
        self._diagnostics_pub.publish(conversions.diagnostic_array(
            now_ns, f'{self.get_name()}: planner', level, message, values))
        self._status = (level, message)
        self._status_ns = now_ns
        self._diagnostics_due = False

    def _solve_percentiles(self, now_ns: int) -> tuple[float, float, float]:
        """p50, p99 and max of the last SOLVE_WINDOW solve times [ms]; the percentiles as
        of at most PERCENTILE_PERIOD ago (or half as many solves)."""
        count = min(self._solves, SOLVE_WINDOW)
        if not count:
            return 0.0, 0.0, 0.0
        solves = self._solve_times[:count]
        done_ns, done_count, p50, p99 = self._percentiles
        if now_ns - done_ns >= PERCENTILE_PERIOD * 1e9 or self._solves >= 2 * done_count:
            p50, p99 = (float(v) for v in np.percentile(solves, [50, 99]) * 1e3)
            self._percentiles = (now_ns, self._solves, p50, p99)
        return p50, p99, float(solves.max()) * 1e3

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    @staticmethod
    def _state_stamp_msg(stamp_ns: int) -> Any:
        from builtin_interfaces.msg import Time

        stamp = Time()
        conversions.set_stamp(stamp, stamp_ns)
        return stamp


def _parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='planner_node', description=__doc__.split('\n')[0])
    parser.add_argument('--floor', action='store_true',
                        help='benchmark floor: republish the last plan, do not plan')
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Run ``planner_node [--floor] [--ros-args ...]`` until SIGINT/SIGTERM; exit status."""
    from rclpy.utilities import remove_ros_args

    args = sys.argv[1:] if argv is None else list(argv)
    options = _parse_args(remove_ros_args(['planner_node', *args])[1:])
    return run_node('planner_node', lambda: PlannerNode(floor=options.floor), args)


if __name__ == '__main__':
    sys.exit(main())
